"""Writes the fuzz targets' seed inputs (fuzz/seeds/<target>/): short call sequences that
reach deep states at once (initialized instances, FMU states, serialization), in the byte
grammar the targets read (fuzz/fuzz_targets/*.rs). Run again after changing that grammar:

    python3 fuzz/seeds/make_seeds.py
"""

from pathlib import Path

HERE = Path(__file__).resolve().parent

# call_sequences: an op is [op, instance, n, vr selectors..., null_vr, op's own bytes...];
# a Real argument is one selector byte (6 = 0.0, 2 = +Inf, 1 = NaN, 9.. = (next - 128) / 16).
ZERO, INF, NAN = [6], [2], [1]


def op(code, *own, inst=0, vrs=()):
    sel = []
    for v in vrs:
        sel += [1, v]  # 1 % 8 != 0: a small value reference
    return [code, inst, len(vrs), *sel, 1, *own]


def instantiate(k):
    return [0, k]  # model k % 3; flags: 0x80 bad GUID, 0x40 empty name, 0x20 ME, 1 logging


def life_cycle(model, steps):
    return (instantiate(model)
            + op(2, 0, *ZERO, *ZERO, 0, *ZERO)  # setup, start 0
            + op(3) + op(4)  # enter, exit initialization
            + sum((op(18, 1, 2) for _ in range(steps)), []))  # steps of 1 ms


def real(x):
    return [9, int(x * 16) + 128]


CALL_SEQUENCES = {
    # TwoLinkArm: steps, inputs, FMU state get/serialize/deserialize/set, reset, free.
    "arm_states": life_cycle(1, 5)
    + op(8, *real(3.0), *real(-2.0), vrs=(0, 1))
    + op(18, 1, 2) + op(14) + op(17, 0, 0, 0) + op(18, 1, 2) + op(15, 1)
    + op(18, 1, 2) + op(23) + op(5) + op(6) + op(1),
    # SlidingModeController with every log category on, a 0.1 s step, refused steps, status.
    "controller_logging": life_cycle(2, 3)
    + op(20, 0, 1) + op(18, 1, 1) + op(18, 0, *INF, 2) + op(18, 1, 0, *NAN)
    + op(19, 2) + op(6) + op(1),
    # JointTrajectory and a second instance; a state taken in one, freed through the other.
    "two_instances": life_cycle(0, 2) + instantiate(0x03)
    + op(2, 0, *ZERO, *ZERO, 0, *ZERO, inst=1) + op(14) + op(16, 0, inst=1)
    + op(22) + op(1, inst=1) + op(1),
}

# deserialize_state: [model, mode, steps before, ...]; mode 2 = the model's own valid state
# with (offset hi, offset lo, byte) overwrites, mode 1 = a valid header around a payload.
DESERIALIZE_STATE = {
    "valid_jt": [0, 2, 1],
    "valid_arm": [1, 2, 3],
    "valid_controller": [2, 2, 2],
    "arm_one_byte": [1, 2, 1, 0, 40, 0xFF],
    "controller_payload": [2, 1, 0] + list(range(64)),
}

for target, seeds in [("call_sequences", CALL_SEQUENCES),
                      ("deserialize_state", DESERIALIZE_STATE)]:
    d = HERE / target
    d.mkdir(exist_ok=True)
    for name, data in seeds.items():
        (d / name).write_bytes(bytes(data))

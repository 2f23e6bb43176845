//! The parts of a plant state that both plant FMUs (the 2-link arm and every robot arm)
//! serialize alike: a head (the model's state version and the experiment tolerance) and the
//! noise generator, the noise of the communication point and the proposed step.

use crate::fmi::codec::{StateReader, StateWriter};
use crate::rng::Xoshiro256;

/// Writes the head of a plant state: `version`, then the experiment tolerance (a flag and
/// the value, 0 when there is none).
pub(crate) fn write_head(w: &mut StateWriter, version: u32, tolerance: Option<f64>) {
    w.u32(version);
    w.bool(tolerance.is_some());
    w.f64(tolerance.unwrap_or(0.0));
}

/// Reads what [`write_head`] wrote, refusing another version (`what` names the model in the
/// message); returns the tolerance.
pub(crate) fn read_head(
    r: &mut StateReader,
    version: u32,
    what: &str,
) -> Result<Option<f64>, String> {
    let found = r.u32()?;
    if found != version {
        return Err(format!(
            "serialized {what} state has version {found}, this FMU reads {version}"
        ));
    }
    let has_tolerance = r.bool()?;
    let tolerance = r.f64()?;
    Ok(has_tolerance.then_some(tolerance))
}

/// Writes the noise generator, the noise of this communication point and the proposed
/// step: the part of a plant state both plant FMUs serialize alike.
pub(crate) fn write_noise_state(w: &mut StateWriter, rng: &Xoshiro256, noise: &[f64], h_next: f64) {
    for x in rng.s {
        w.u64(x);
    }
    for &x in noise {
        w.f64(x);
    }
    w.f64(h_next);
}

/// Reads what [`write_noise_state`] wrote, into `noise`; returns the generator and the step.
pub(crate) fn read_noise_state(
    r: &mut StateReader,
    noise: &mut [f64],
) -> Result<(Xoshiro256, f64), String> {
    let mut s = [0u64; 4];
    for v in &mut s {
        *v = r.u64()?;
    }
    let rng = Xoshiro256::from_state(s)
        .ok_or("serialized state holds the all-zero noise generator state")?;
    for v in noise.iter_mut() {
        *v = r.f64()?;
    }
    Ok((rng, r.f64()?))
}

"""The set-up scripts' detection of missing system packages (scripts/setup.sh).

A fresh machine of the project's kind has libclang-cpp14 (``libclang-cpp.so.14``, the C++
interface) but not libclang1-14 (``libclang.so.1``, what bindgen loads): the detection must
ask for libclang-dev there. Each case builds a fake root and asks the script what is missing.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def missing(root: Path) -> list[str]:
    out = subprocess.run(
        ["bash", "-c", 'source scripts/setup.sh && missing_system_packages "$1"', "setup", str(root)],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
        env={"PATH": "/usr/bin:/bin", "HOME": str(root)},
    )
    return out.stdout.split()


def touch(root: Path, rel: str) -> None:
    p = root / rel
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_bytes(b"")


HEADERS = "usr/lib/llvm-14/lib/clang/14.0.6/include/stddef.h"


def test_only_libclang_cpp_asks_for_libclang_dev(tmp_path):
    touch(tmp_path, "usr/lib/llvm-14/lib/libclang-cpp.so.14")
    touch(tmp_path, "usr/lib/x86_64-linux-gnu/libclang-cpp.so.14")
    touch(tmp_path, HEADERS)
    assert missing(tmp_path) == ["libclang-dev"]


def test_empty_root_asks_for_libclang_dev(tmp_path):
    assert missing(tmp_path) == ["libclang-dev"]


@pytest.mark.parametrize(
    "lib",
    [
        "usr/lib/llvm-14/lib/libclang.so.1",
        "usr/lib/llvm-14/lib/libclang-14.so.1",
        "usr/lib/llvm-14/lib/libclang.so",
        "usr/lib/x86_64-linux-gnu/libclang-14.so.14.0.6",
    ],
)
def test_loadable_libclang_with_headers_is_enough(tmp_path, lib):
    touch(tmp_path, "usr/lib/llvm-14/lib/libclang-cpp.so.14")
    touch(tmp_path, lib)
    touch(tmp_path, HEADERS)
    assert missing(tmp_path) == []


def test_library_without_clang_headers_asks_for_libclang_dev(tmp_path):
    # libclang1-14 alone: bindgen loads it but cannot find stddef.h for the FMI headers.
    touch(tmp_path, "usr/lib/llvm-14/lib/libclang.so.1")
    assert missing(tmp_path) == ["libclang-dev"]

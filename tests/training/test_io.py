"""Atomic writes leave either the old file or the new one, never a partial or private one."""

from __future__ import annotations

import os
import stat

import pytest

from morl.io import atomic_write_bytes, atomic_write_json


def test_atomic_write_replaces_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "sub" / "data.bin"
    atomic_write_bytes(target, b"old")
    atomic_write_bytes(target, b"new")
    assert target.read_bytes() == b"new"
    assert sorted(p.name for p in target.parent.iterdir()) == ["data.bin"]


def test_atomic_write_follows_the_umask(tmp_path):
    previous = os.umask(0o022)
    try:
        path = atomic_write_json(tmp_path / "config.json", {"seed": 1})
    finally:
        os.umask(previous)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


def test_failed_write_keeps_the_old_file(tmp_path):
    target = tmp_path / "run.json"
    atomic_write_json(target, {"ok": True})
    with pytest.raises(TypeError, match="cannot write object as JSON"):
        atomic_write_json(target, {"bad": object()})
    assert target.read_text() == '{\n  "ok": true\n}\n'
    assert [p.name for p in tmp_path.iterdir()] == ["run.json"]

"""Compiled functions agree with the CasADi VM; the cache is used, checked and repaired;
compiler problems give a clear CodegenError."""

from __future__ import annotations

import json
import time

import casadi as ca
import numpy as np
import pytest

from reactdsl.codegen import CodegenError, Compiler, Library, build_library
from reactdsl.codegen.manifest import MANIFEST_NAME


def vm_outputs(f: ca.Function, args: list[np.ndarray]) -> list[np.ndarray]:
    """The CasADi VM's outputs as dense numpy arrays of the compiled shapes."""
    outs = f(*args)
    outs = outs if isinstance(outs, tuple) else (outs,)
    return [np.array(ca.densify(o)) for o in outs]


def random_inputs(f: ca.Function, rng: np.random.Generator) -> list[np.ndarray]:
    return [rng.standard_normal(f.size_in(i)) for i in range(f.n_in())]


def test_agrees_with_vm(functions, cache_root) -> None:
    lib = build_library(functions, name="test lib")
    rng = np.random.default_rng(0)
    for name, f in functions.items():
        g = lib[name]
        assert g.n_in == f.n_in() and g.n_out == f.n_out()
        for _ in range(20):
            args = random_inputs(f, rng)
            call_args = [a.ravel() if a.shape[1] == 1 else a for a in args]
            got = g(*call_args)
            views = g.call_views(*call_args)
            for out, view, ref in zip(got, views, vm_outputs(f, args), strict=True):
                assert out.shape == (ref.shape[0],) if ref.shape[1] == 1 else ref.shape
                np.testing.assert_allclose(out.reshape(ref.shape), ref, rtol=0, atol=1e-12)
                np.testing.assert_array_equal(view, out)
    # sparse outputs: structural zeros are zero, the Jacobian really is sparse in CasADi
    sp = functions["sparse-outputs"]
    assert not sp.sparsity_out(0).is_dense() and not sp.sparsity_out(1).is_dense()
    assert not functions["mode 3"].sparsity_out(1).is_dense()


def test_call_into_and_eval(cache_root, make_controller) -> None:
    f = make_controller()
    g = build_library([f])["m3"]
    q, qd, t = np.array([0.1, -0.2, 0.3]), np.array([1.0, 2.0, -1.0]), 0.7
    outs = [np.empty(s) for s in g.shapes_out]
    g.call_into([q, qd, t], outs)
    ref = vm_outputs(f, [q, qd, t])
    for o, r in zip(outs, ref, strict=True):
        np.testing.assert_allclose(o.reshape(r.shape), r, atol=1e-12, rtol=0)
    g.inputs[0][:] = q
    g.inputs[1][:] = qd
    g.inputs[2][:] = t
    g.eval()
    np.testing.assert_allclose(g.outputs[1], ref[1], atol=1e-12, rtol=0)
    # inputs given as column vectors or lists are accepted; wrong sizes are not
    a = g(q.reshape(3, 1), list(qd), np.array([[t]]))
    np.testing.assert_allclose(a[0], outs[0], atol=0)
    with pytest.raises(ValueError):
        g(np.zeros(4), qd, t)
    with pytest.raises(TypeError):
        g(q, qd)


def test_cache_hit_without_codegen_or_compiler(functions, cache_root, monkeypatch) -> None:
    parts = {"spec": json.dumps({"task": "x"}), "urdf": b"<robot/>"}
    first = build_library(functions, key_parts=parts)
    assert not first.from_cache
    first.close()

    def forbidden(*_a, **_k):
        raise AssertionError("must not run on a cache hit")

    monkeypatch.setattr(Compiler, "compile", forbidden)
    t0 = time.perf_counter()
    lib = build_library(forbidden, key_parts=parts)  # functions not even built
    elapsed = time.perf_counter() - t0
    assert lib.from_cache and elapsed < 1.0
    assert lib.key == first.key
    assert set(lib) == set(functions)
    monkeypatch.undo()
    assert build_library(functions, key_parts=parts, flags=["-O0"]).key != first.key


def test_source_keyed_cache_and_manifest(functions, cache_root) -> None:
    a = build_library(functions, name="m")
    b = build_library(functions, name="m")
    assert not a.from_cache and b.from_cache and a.key == b.key
    m = json.loads((a.folder / MANIFEST_NAME).read_text())
    assert m["key"] == a.key and m["key_mode"] == "source"
    assert m["functions"][0]["name"] == "mode 3" and m["functions"][0]["c_name"] == "mode_3"
    assert m["functions"][0]["outputs"][1] == {"name": "J", "shape": [3, 3], "nnz": 5}
    assert {"casadi", "reactdsl", "compiler_version", "flags"} <= set(m["environment"])
    assert a.folder.parent == cache_root


def test_corrupted_library_is_rebuilt(functions, cache_root) -> None:
    lib = build_library(functions, key_parts={"k": 1})
    so = lib.library_path
    lib.close()  # unload before truncating: a mapped file must not shrink under us
    data = so.read_bytes()
    so.write_bytes(data[: len(data) // 2])
    again = build_library(functions, key_parts={"k": 1})
    assert not again.from_cache and again.library_path.stat().st_size == len(data)
    np.testing.assert_allclose(again["mode 3"](np.ones(3), np.ones(3), 0.5)[0],
                               vm_outputs(functions["mode 3"], [np.ones(3), np.ones(3), 0.5])[0]
                               .ravel(), atol=1e-12)
    again.close()
    (again.folder / MANIFEST_NAME).write_text("{not json")
    assert not build_library(functions, key_parts={"k": 1}).from_cache


def test_explicit_output_folder(functions, tmp_path, make_sparse) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "graph.json").write_text("{}")  # other files in the folder survive
    a = build_library(functions, out_dir=out, key_parts={"v": 1})
    assert a.folder == out.resolve() and (out / "graph.json").exists()
    old_so = a.library_path
    b = build_library(functions, out_dir=out, key_parts={"v": 1})
    assert b.from_cache
    c = build_library({"only": make_sparse()}, out_dir=out, key_parts={"v": 2})
    assert not c.from_cache and list(c) == ["only"] and not old_so.exists()
    assert Library.open(out)["only"].n_out == 4
    assert not list(out.glob(".tmp-*"))


def test_missing_compiler(functions, cache_root, monkeypatch) -> None:
    monkeypatch.setenv("CC", "/nonexistent/bin/cc")
    with pytest.raises(CodegenError, match="not found.*CC"):
        build_library(functions)


def test_failed_compile(functions, cache_root) -> None:
    with pytest.raises(CodegenError) as info:
        build_library(functions, flags=["-O1", "-fno-such-flag-xyz"])
    msg = str(info.value)
    assert "C compilation failed" in msg and "-fno-such-flag-xyz" in msg
    assert "error" in msg.lower()
    assert not [p for p in cache_root.iterdir() if p.name.startswith(".tmp")]


def test_concurrent_builders_do_not_corrupt(functions, cache_root) -> None:
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(4) as pool:
        libs = list(pool.map(lambda _: build_library(functions, key_parts={"c": 1}), range(4)))
    assert len({lib.key for lib in libs}) == 1
    for lib in libs:
        assert lib["mode 3"](np.ones(3), np.ones(3), 0.1)[0].shape == (3,)
    entries = [p for p in cache_root.iterdir() if not p.name.startswith(".")]
    assert len(entries) == 1 and not list(cache_root.glob(".tmp-*"))


@pytest.mark.parametrize("foreign", ["README.md", "manifest.json", "notes/"])
def test_explicit_output_folder_of_other_files_is_refused(functions, tmp_path, foreign) -> None:
    """An existing folder that is not a build folder (``-o .`` in a project): refused, not
    filled with build files, and nothing in it is touched (issue 14)."""
    out = tmp_path / "project"
    out.mkdir()
    if foreign.endswith("/"):
        (out / foreign).mkdir()
    else:
        (out / foreign).write_text('{"name": "a web app"}')  # not a reactdsl manifest
    before = sorted(p.name for p in out.iterdir())
    with pytest.raises(CodegenError, match=r"not a reactdsl build folder.*" + foreign.strip("/")
                       + r".*name a new or empty folder"):
        build_library(functions, name="m", out_dir=out, key_parts={"v": 1})
    assert sorted(p.name for p in out.iterdir()) == before
    if foreign == "manifest.json":
        assert (out / foreign).read_text() == '{"name": "a web app"}'


def test_explicit_output_folder_of_a_killed_build_is_used(functions, tmp_path) -> None:
    """A folder holding only what a build of this library writes (a lock, a source, a
    killed build's temporary folder) is a build folder."""
    out = tmp_path / "out"
    (out / ".tmp-0123456789ab-p999999-x").mkdir(parents=True)
    (out / ".lock").write_text("")
    (out / "m.c").write_text("/* an older build */")
    lib = build_library(functions, name="m", out_dir=out, key_parts={"v": 1})
    assert lib.folder == out.resolve() and not list(out.glob(".tmp-*"))

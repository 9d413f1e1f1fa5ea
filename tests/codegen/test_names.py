"""Names from task files become valid, distinct C identifiers and file names."""

from __future__ import annotations

import re

import casadi as ca

from reactdsl.codegen.names import (
    C_KEYWORDS,
    DERIVED_SUFFIXES,
    MAX_FILE_STEM,
    MAX_IDENTIFIER,
    sanitize_file_stem,
    unique_c_names,
)

CASADI_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*_?$")

AWKWARD = ["mode 3", "mode-3", "mode_3", "mode__3", "3mode", "42", "", "   ", "int", "while",
           "main", "sin", "casadi_f0", "Überflieger", "日本", "grasp/left", "a" * 300,
           "a" * 299 + "b", "f", "f_work", "f_n_in", "_private", "-x-", "rdcg_s0", "é"]


def test_identifiers_are_valid_and_distinct() -> None:
    mapping = unique_c_names(AWKWARD)
    assert list(mapping) == AWKWARD
    idents = list(mapping.values())
    assert len(set(idents)) == len(idents)
    for ident in idents:
        assert CASADI_NAME.match(ident), ident
        assert ident not in C_KEYWORDS and len(ident) <= MAX_IDENTIFIER
        assert not ident.lower().startswith("casadi")
        x = ca.SX.sym("x")
        ca.Function(ident, [x], [x])  # CasADi accepts it
    symbols = [i + s for i in idents for s in DERIVED_SUFFIXES]
    assert len(set(symbols)) == len(symbols)  # no derived symbol clashes across functions


def test_examples() -> None:
    m = unique_c_names(["mode 3", "mode-3", "3mode", "int", "Überflieger"])
    assert m == {"mode 3": "mode_3", "mode-3": "mode_3_2", "3mode": "f_3mode",
                 "int": "f_int", "Überflieger": "Uberflieger"}


def test_valid_names_are_kept() -> None:
    assert unique_c_names(["m3", "grasp_left"]) == {"m3": "m3", "grasp_left": "grasp_left"}


def test_file_stems() -> None:
    for name in ["../etc/passwd", "my task.yaml", ".hidden", "", "日本", "x" * 500]:
        stem = sanitize_file_stem(name)
        assert re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_-]*", stem), stem
        assert len(stem) <= MAX_FILE_STEM
    assert sanitize_file_stem("x" * 500) != sanitize_file_stem("x" * 499)

"""An error line stays one printable line of bounded length whatever it echoes: lone
surrogates escaped, long values cut with "...", huge integers described, at the exact limits."""

from __future__ import annotations

from sim_core.errors import MAX_EXPECTED_CHARS, MAX_SHOWN_CHARS, InputError, shown


def test_a_lone_surrogate_is_shown_escaped() -> None:
    assert str(InputError("f", "k\ud800", "bad \udfff")) == "f: k\\ud800: bad \\udfff"
    assert shown("a\ud800") == "'a\\ud800'"


def test_the_expected_part_is_cut_after_600_characters() -> None:
    assert MAX_EXPECTED_CHARS == 600
    exact = "e" * 600
    assert str(InputError("f", "k", exact)) == f"f: k: {exact}"
    assert str(InputError("f", "k", exact + "E")) == f"f: k: {exact}..."


def test_a_string_is_cut_after_80_characters() -> None:
    assert MAX_SHOWN_CHARS == 80
    assert shown("s" * 80) == repr("s" * 80)
    assert shown("s" * 81) == repr("s" * 80) + "..."
    assert shown("abcdef", limit=3) == "'abc'..."


def test_any_other_value_is_cut_after_its_limit_plus_five() -> None:
    # a repr has no quotes to keep, so it gets the 5 characters of "'...'" a string's cut costs
    assert shown(b"x" * 82) == repr(b"x" * 82)  # b'...': 85 characters, kept whole
    assert shown(b"x" * 83) == repr(b"x" * 83)[:85] + "..."
    value = list(range(40))
    assert shown(value) == repr(value)[:85] + "..."


def test_integers_above_256_bits_are_described_by_their_digits() -> None:
    assert shown(2**255) == repr(2**255)  # 256 bits, 77 digits: shown whole
    assert shown(-(2**255)) == repr(-(2**255))
    assert shown(2**256) == "an integer of about 78 digits"  # 257 bits: 257 * log10(2) = 77.4
    assert shown(True) == "True"

"""Seeded fuzzing of the model-file reader and of the Python API (issue 11).

Mutants of the shipped model files (the turbo-chiller file and the files ``io.dumps`` writes for
the Jeffcott and dual-spool examples) and of the component constructors' arguments. Every outcome
must be a valid model or the documented error (``ModelFileError`` / ``ValueError``) whose message
names the key (field) and, for files, the line where the mutation was made. Nothing compiles
JAX code, so the whole module runs in a few seconds; the mutant counts are fixed by the seeds.

The expected line is worked out here, independently of the reader's own line locator: the
shipped files are written by ``io.dumps`` (one ``key = value`` per line, long arrays over several
lines ending in a lone ``]``), so a small scanner of that layout gives each key's line.
"""

from __future__ import annotations

import collections
import re
import time
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

import jaxrotor as jr
from jaxrotor import io
from jaxrotor.analysis.harmonic import Unbalance
from jaxrotor.examples import dual_spool, jeffcott
from jaxrotor.io import ModelFileError
from jaxrotor.model.case import Model

SHIPPED = Path(jr.__file__).parent / "examples" / "turbo_chiller.toml"
N_FILE_MUTANTS = 1500
N_API_MUTANTS = 400
_INT_KEYS = re.compile(r"(node|node_a|node_b|driving_node|driven_node|format_version)")
_HEADER = re.compile(r"^(\[\[?)([a-z_]+)\]\]?(\s*#.*)?$")
_KEYLINE = re.compile(r"^([A-Za-z_]+) = (.*)$")


def _sources() -> dict[str, str]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return {
            "turbo_chiller.toml": SHIPPED.read_text(encoding="utf-8"),
            "jeffcott.toml": io.dumps(jeffcott.build()),
            "dual_spool.toml": io.dumps(dual_spool.build()),
        }


class Entry:
    """One ``key = value`` of a file: 1-based first and last line, its table and index."""

    def __init__(self, line, last, table, index, key):
        self.line, self.last, self.table, self.index, self.key = line, last, table, index, key


def index_file(text: str) -> tuple[list[Entry], dict[tuple, int]]:
    """Entries and the header line of every (table, index) of a file in the writer's layout."""
    entries, headers = [], {}
    counts: collections.Counter = collections.Counter()
    table, index = None, None
    lines = text.split("\n")
    n = 0
    while n < len(lines):
        line = lines[n]
        h = _HEADER.match(line)
        if h:
            table = h.group(2)
            index = counts[table] if h.group(1) == "[[" else None
            counts[table] += 1
            headers[(table, index)] = n + 1
            n += 1
            continue
        k = _KEYLINE.match(line)
        if k and table is not None:
            last = n
            if k.group(2) == "[":
                while lines[last] != "]":
                    last += 1
            entries.append(Entry(n + 1, last + 1, table, index, k.group(1)))
            n = last + 1
            continue
        n += 1
    return entries, headers


def _value(doc: dict, e: Entry):
    t = doc[e.table]
    return (t if e.index is None else t[e.index])[e.key]


def _replace(text: str, e: Entry, new_value: str) -> str:
    lines = text.split("\n")
    lines[e.line - 1 : e.last] = [f"{e.key} = {new_value}"]
    return "\n".join(lines)


def _wrong_type(e: Entry, v) -> str:
    if isinstance(v, bool):
        return '"yes"'
    if isinstance(v, str):
        return "42"
    if isinstance(v, dict):
        return "3"
    if isinstance(v, int) and _INT_KEYS.fullmatch(e.key):
        return "1.5"
    return '"oops"'


def _num_text(x: float) -> str:
    return repr(float(x)) if np.isfinite(x) else "nan"


# ----------------------------------------------------------------------------- mutants
# Each mutant: (operator, text, expectation). Expectations:
#   ("at", line, table, index, key): a ModelFileError exactly there (key None: no key named).
#   ("line", line): a ModelFileError at that line (TOML syntax / encoding level, no key).
#   ("valid_same",): loads, and equals the unmutated model bit for bit.
#   ("located",): valid, or a ModelFileError whose line is that of the key (or table header)
#       it names, in the mutant text.


def file_mutants(seed: int, n: int):
    rng = np.random.default_rng(seed)
    sources = _sources()
    parsed = {name: (index_file(t), tomllib.loads(t)) for name, t in sources.items()}
    names = sorted(sources)
    ops = (
        "wrong_type",
        "non_finite",
        "typo_key",
        "duplicate_key",
        "delete_key",
        "negate",
        "zero",
        "scale",
        "node_far",
        "bad_reference",
        "huge_integer",
        "long_integer",
        "deep_nesting",
        "separator_then_wrong_type",
        "crlf_then_wrong_type",
        "bom",
    )
    for _ in range(n):
        name = names[rng.integers(len(names))]
        text = sources[name]
        ((entries, headers), doc) = parsed[name]
        op = ops[rng.integers(len(ops))]
        e = entries[rng.integers(len(entries))]
        v = _value(doc, e)
        at = ("at", e.line, e.table, e.index, e.key)
        if op == "wrong_type":
            yield op, name, _replace(text, e, _wrong_type(e, v)), at
        elif op == "non_finite":
            bad = ("nan", "inf", "-inf")[rng.integers(3)]
            if isinstance(v, bool) or not isinstance(v, int | float | list):
                continue
            if isinstance(v, list):
                if not v or not all(isinstance(x, int | float) for x in v):
                    continue
                vals = [_num_text(x) for x in v]
                vals[rng.integers(len(vals))] = bad
                yield op, name, _replace(text, e, "[" + ", ".join(vals) + "]"), at
            else:
                yield op, name, _replace(text, e, bad), at
        elif op == "typo_key":
            lines = text.split("\n")
            new = e.key + "_typo"
            lines[e.line - 1] = lines[e.line - 1].replace(e.key, new, 1)
            yield op, name, "\n".join(lines), ("at", e.line, e.table, e.index, new)
        elif op == "duplicate_key":
            if e.last != e.line:
                continue
            lines = text.split("\n")
            lines.insert(e.line, lines[e.line - 1])
            yield op, name, "\n".join(lines), ("line", e.line + 1)
        elif op == "delete_key":
            lines = text.split("\n")
            del lines[e.line - 1 : e.last]
            yield op, name, "\n".join(lines), ("located",)
        elif op in ("negate", "zero", "scale"):
            if isinstance(v, bool) or not isinstance(v, int | float | list):
                continue
            if isinstance(v, list) and not all(isinstance(x, int | float) for x in v):
                continue

            def f(x, op=op):
                if op == "negate":
                    return -x if x else -1.0
                if op == "zero":
                    return 0
                return x * (1e6 if rng.random() < 0.5 else 1e-6)

            if isinstance(v, list):
                vals = list(v)
                j = rng.integers(len(vals))
                vals[j] = f(vals[j])
                new = "[" + ", ".join(repr(x) for x in vals) + "]"
            else:
                new = repr(f(v))
            yield op, name, _replace(text, e, new), ("located",)
        elif op == "node_far":
            if not (
                isinstance(v, int)
                and not isinstance(v, bool)
                and e.key.startswith(("node", "driv"))
            ):
                continue
            yield op, name, _replace(text, e, str(v + 1000)), at
        elif op == "bad_reference":
            if e.key not in (
                "shaft",
                "shaft_a",
                "shaft_b",
                "driving_shaft",
                "driven_shaft",
                "speed_shaft",
            ) and not (e.table == "shaft" and e.key == "material" and isinstance(v, str)):
                continue
            yield op, name, _replace(text, e, '"no_such_thing"'), at
        elif op == "huge_integer":
            # beyond Python's 4300-digit limit for int(): tomllib itself fails; the line is
            # still named.
            yield op, name, _replace(text, e, "1" + "0" * 5000), ("line", e.line)
        elif op == "long_integer":
            # 400 digits: a valid TOML integer, but no float holds it: the key is named.
            if not isinstance(v, int | float) or isinstance(v, bool):
                continue
            yield op, name, _replace(text, e, "1" + "0" * 400), at
        elif op == "deep_nesting":
            yield op, name, _replace(text, e, "[" * 60 + "]" * 60), ("line", e.line)
        elif op == "separator_then_wrong_type":
            # U+2028, U+2029 or U+0085 in a comment above the mutation: TOML does not count them
            # as line breaks, so the line numbers must not shift.
            sep = ("\u2028", "\u2029", "\u0085")[rng.integers(3)]
            lines = _replace(text, e, _wrong_type(e, v)).split("\n")
            k = rng.integers(e.line - 1)  # any line above; line 1 is always a comment
            lines[k] = lines[k] + f"  # note{sep}more"
            yield op, name, "\n".join(lines), at
        elif op == "crlf_then_wrong_type":
            yield op, name, _replace(text, e, _wrong_type(e, v)).replace("\n", "\r\n"), at
        elif op == "bom":
            yield op, name, "\ufeff" + text, ("valid_same",)


def _expected_line(text: str, err: ModelFileError) -> int | None:
    """Where the error must point, from this file's own layout: the line of the key it names
    in its table, else the table's header."""
    entries, headers = index_file(text.replace("\r\n", "\n").removeprefix("\ufeff"))
    if err.table is None:
        for e in entries:
            if e.key == err.key and e.table is None:
                return e.line
        return None if err.key is None else headers.get((err.key, None))
    for e in entries:
        if (e.table, e.index, e.key) == (err.table, err.index, err.key):
            return e.line
    return headers.get((err.table, err.index))


def _check_file_outcome(op, name, text, expect, originals):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = io.loads(text, path=name)
    except ModelFileError as err:
        msg = str(err)
        assert err.path == name, (op, msg)
        assert msg.startswith(f"{name}:{err.line}: " if err.line is not None else f"{name}: ")
        kind = expect[0]
        assert kind != "valid_same", (op, msg)
        if kind == "at":
            _, line, table, index, key = expect
            assert (err.line, err.table, err.index, err.key) == (line, table, index, key), (
                op,
                expect,
                msg,
            )
            if key is not None:
                assert f"key '{key}'" in msg, (op, msg)
        elif kind == "line":
            assert err.line == expect[1], (op, expect, msg)
        else:
            exp = _expected_line(text, err)
            if err.table is None and err.key is None:
                # a whole-model error (e.g. a System check across tables): no single key
                assert err.line in (None, 1), (op, msg)
                return "error (model level)"
            assert exp is not None and err.line == exp, (op, exp, msg)
            if err.key is not None:
                assert f"key '{err.key}'" in msg, (op, msg)
        return "error"
    assert expect[0] in ("located", "valid_same"), (op, expect, "loaded without error")
    if expect[0] == "valid_same":
        assert io.differences(model, originals[name]) == [], op
    # Whatever loads also saves to a file that loads back identically (one validation).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        again = io.loads(io.dumps(model))
    assert io.differences(again, model) == [], op
    return "valid"


def test_fuzz_model_files():
    t0 = time.perf_counter()
    originals = {name: io.loads(t) for name, t in _sources().items()}
    counts: collections.Counter = collections.Counter()
    n = 0
    for op, name, text, expect in file_mutants(seed=11, n=N_FILE_MUTANTS):
        outcome = _check_file_outcome(op, name, text, expect, originals)
        counts[(op, outcome)] += 1
        n += 1
    elapsed = time.perf_counter() - t0
    per_op = collections.defaultdict(dict)
    for (op, outcome), k in sorted(counts.items()):
        per_op[op][outcome] = k
    print(f"\n{n} file mutants in {elapsed:.1f} s:")
    for op, d in per_op.items():
        print(f"  {op:28s} {d}")
    # every operator ran; the strict ones always failed at the mutated key
    assert len(per_op) == 16 and n > 1000
    for op in ("wrong_type", "non_finite", "typo_key", "huge_integer", "deep_nesting"):
        assert set(per_op[op]) == {"error"}, (op, per_op[op])
    assert set(per_op["bom"]) == {"valid"}
    # the loose operators produce both outcomes (they are not all trivially valid or invalid)
    for op in ("negate", "scale", "delete_key"):
        assert {"valid", "error"} <= set(per_op[op]), (op, per_op[op])


def test_fuzz_file_bytes(tmp_path):
    """Byte-level mutants read through ``io.load``: Latin-1 and stray bytes at a known line,
    UTF-16 files, a UTF-8 byte-order mark, a folder."""
    rng = np.random.default_rng(12)
    counts: collections.Counter = collections.Counter()
    for name, text in _sources().items():
        raw = text.encode("utf-8")
        lines = raw.split(b"\n")
        for k in rng.choice(len(lines) - 1, size=20, replace=False):
            for bad in (b"# \xb5m", b"\xff", b"x = \xe9"):
                mutated = lines.copy()
                mutated[k] = bad + b" " + mutated[k] if bad != b"\xff" else bad + mutated[k]
                p = tmp_path / f"{name}.{k}.toml"
                p.write_bytes(b"\n".join(mutated))
                with pytest.raises(ModelFileError) as info:
                    io.load(p)
                assert info.value.path == str(p) and info.value.line == k + 1, str(info.value)
                assert str(info.value).startswith(f"{p}:{k + 1}: byte 0x")
                counts["non-UTF-8 byte"] += 1
        for enc in ("utf-16", "utf-16-be", "utf-32"):
            p = tmp_path / f"{name}.{enc}.toml"
            p.write_bytes(
                text.encode(enc) if enc != "utf-16-be" else b"\xfe\xff" + text.encode(enc)
            )
            with pytest.raises(ModelFileError, match="UTF-(16|32) encoded") as info:
                io.load(p)
            assert info.value.path == str(p)
            counts["UTF-16/32"] += 1
        p = tmp_path / f"{name}.bom.toml"
        p.write_bytes(b"\xef\xbb\xbf" + raw)
        assert io.differences(io.load(p), io.loads(text)) == []
        counts["UTF-8 BOM (valid)"] += 1
    with pytest.raises(ModelFileError, match="is a directory") as info:
        io.load(tmp_path)
    assert info.value.path == str(tmp_path)
    print(f"\nbyte-level mutants: {dict(counts)}")
    assert counts["non-UTF-8 byte"] == 180


# ----------------------------------------------------------------------------- API mutants
_BAD_VALUES = {
    "complex": np.array(1e8 * (1 + 0.05j)),
    "float32": np.float32(1.5),
    "float32 array": np.ones(3, np.float32),
    "nan": float("nan"),
    "inf": float("inf"),
    "negative": -1.0,
    "zero": 0.0,
    "none": None,
    "string": "12",
    "bool": True,
    "2-D": np.ones((2, 2)),
    "empty": np.array([]),
    "huge": 1e308,
    "object": object(),
}


def _api_cases():
    """(constructor, valid keyword arguments, fields to mutate)."""
    steel = jr.Material(rho=7833.0, E=200e9, G=79.3e9)
    return [
        (jr.Material, dict(rho=7833.0, E=200e9, G=79.3e9), ("rho", "E", "G")),
        (
            jr.Shaft,
            dict(name="rotor", lengths=[0.25] * 4, outer_diameters=[0.05] * 4, material=steel),
            ("lengths", "outer_diameters", "inner_diameters", "speed_ratio", "material", "name"),
        ),
        (
            jr.Disk,
            dict(shaft="rotor", node=2, mass=20.0, Ip=0.2, It=0.1),
            ("mass", "Ip", "It", "node"),
        ),
        (
            jr.Bearing,
            dict(shaft="rotor", node=0, kxx=1e8, kyy=1e8, cxx=1e3, cyy=1e3),
            ("kxx", "kxy", "cyy", "speeds", "node", "shaft"),
        ),
        (
            Unbalance,
            dict(shaft="rotor", node=2, magnitude=1e-4, angle=0.0),
            ("magnitude", "angle", "node", "shaft"),
        ),
        (
            Model,
            dict(
                name="m",
                unbalances=(),
                probes=(("p", "rotor", 2),),
                speed_range=(0.0, 1000.0),
                rated_speed=500.0,
            ),
            ("name", "speed_range", "rated_speed", "probes", "unbalances", "description"),
        ),
    ]


def _system(**parts):
    shaft = parts.pop("shaft", None) or jr.Shaft(
        "rotor", lengths=[0.25] * 4, outer_diameters=[0.05] * 4
    )
    disks = parts.pop("disks", [jr.Disk("rotor", 2, mass=20.0, Ip=0.2, It=0.1)])
    bearings = parts.pop(
        "bearings", [jr.Bearing("rotor", n, kxx=1e8, kyy=1e8, cxx=1e3, cyy=1e3) for n in (0, 4)]
    )
    return jr.System(shafts=[shaft], disks=disks, bearings=bearings)


def _as_model(obj) -> Model | None:
    """A Model holding ``obj`` (None if the cross-references reject it: a ValueError)."""
    if isinstance(obj, Model):
        return obj
    if isinstance(obj, jr.Material):
        sys = _system(
            shaft=jr.Shaft("rotor", lengths=[0.25] * 4, outer_diameters=[0.05] * 4, material=obj)
        )
        return Model("m", sys, ())
    if isinstance(obj, jr.Shaft):
        disks = [jr.Disk(obj.name, min(2, obj.n_elements), mass=20.0, Ip=0.2, It=0.1)]
        bearings = [jr.Bearing(obj.name, 0, kxx=1e8, kyy=1e8)]
        return Model("m", jr.System(shafts=[obj], disks=disks, bearings=bearings), ())
    if isinstance(obj, jr.Disk):
        return Model("m", _system(disks=[obj]), ())
    if isinstance(obj, jr.Bearing):
        return Model("m", _system(bearings=[obj]), ())
    return Model("m", _system(), (obj,))


def test_fuzz_api_inputs():
    """Seeded bad values for one field at a time of each constructor: a valid object, or a
    ValueError that names the field. A valid one, put in a Model, saves to a file that loads
    back identically (the API and the file format accept the same things)."""
    rng = np.random.default_rng(13)
    cases = _api_cases()
    bad_names = sorted(_BAD_VALUES)
    counts: collections.Counter = collections.Counter()
    base_system = _system()
    for _ in range(N_API_MUTANTS):
        ctor, kwargs, fields = cases[rng.integers(len(cases))]
        field = fields[rng.integers(len(fields))]
        bad = bad_names[rng.integers(len(bad_names))]
        kw = dict(kwargs)
        if ctor is Model:
            kw["system"] = base_system
        kw[field] = _BAD_VALUES[bad]
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", np.exceptions.ComplexWarning)
                obj = ctor(**kw)
        except ValueError as err:
            assert field in str(err) or field.rstrip("s") in str(err), (
                ctor.__name__,
                field,
                bad,
                str(err),
            )
            counts[(ctor.__name__, "ValueError")] += 1
            continue
        try:
            model = _as_model(obj)
        except ValueError as err:  # cross-reference checks of System / Model
            assert field in str(err), (ctor.__name__, field, bad, str(err))
            counts[(ctor.__name__, "valid, rejected in a System")] += 1
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            text = io.dumps(model)
        again = io.loads(text)
        assert io.differences(again, model) == [], (ctor.__name__, field, bad)
        counts[(ctor.__name__, "valid, saves and loads")] += 1
    print(f"\n{N_API_MUTANTS} API mutants: {dict(sorted(counts.items()))}")
    assert sum(counts.values()) == N_API_MUTANTS
    assert sum(k for (c, o), k in counts.items() if o == "ValueError") > N_API_MUTANTS // 2

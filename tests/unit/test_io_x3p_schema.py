"""honed's X3P output is valid against the ISO 5436-2 schema, in both revisions.

The official schemas (the openGPS ``iso5436_2.xsd`` of 2007 and its 2020 amendment) are
LGPL-3.0-or-later, so they are not vendored here (honed depends on no GPL-family code or data).
Two checks instead:

1. Always: :class:`Structure`, an independent encoding of the schema's content model written
   from the standard (ISO 25178-72 / ISO 5436-2 element order, occurrences, enumerations and
   value types; the 2020 amendment makes ``DataType`` and ``Increment`` mandatory, makes
   ``CalibrationDate`` optional and allows several ``VendorSpecificID``).  Negative controls
   show it rejects what the schema rejects, among them honed 0.1's integer file with missing
   points (``ValidPointsLink`` without ``MD5ChecksumValidPoints``, the invalid output of
   issue 17).
2. By hand, when the official schemas are at hand: ``python -m tests.unit.test_io_x3p_schema
   DIR`` (DIR holding ``iso5436_2_2007.xsd`` and ``iso5436_2_2020.xsd``) validates the same
   files and controls with xmlschema (MIT) against them (:func:`check_official_schema`).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest

from honed.edge.profile import make_profile, make_surface
from honed.io.x3p import write_x3p

Check = Callable[[str], bool]


def _double(text: str) -> bool:
    return (
        re.fullmatch(r"\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*|\s*-?INF\s*|\s*NaN\s*", text)
        is not None
    )


def _unsigned(text: str) -> bool:
    return re.fullmatch(r"\s*\+?\d+\s*", text) is not None


def _hex(text: str) -> bool:
    return re.fullmatch(r"\s*([0-9a-fA-F]{2})*\s*", text) is not None


def _datetime(text: str) -> bool:
    pattern = r"-?\d{4,}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?(Z|[+-]\d\d:\d\d)?"
    if re.fullmatch(pattern, text.strip()) is None:
        return False
    try:
        datetime.fromisoformat(text.strip().replace("Z", "+00:00"))
    except ValueError:
        return False
    return True


def _enum(*values: str) -> Check:
    return lambda text: " ".join(text.split()) in values


def _text(text: str) -> bool:
    return True


def _rotation(text: str) -> bool:
    return _double(text) and -1.0 <= float(text) <= 1.0


@dataclass
class Element:
    """A schema element: its children in order (``name, min, max``) or a check of its text."""

    children: list[tuple[str, int, int | None]] = field(default_factory=list)
    choices: list[tuple[str, ...]] = field(default_factory=list)  # groups of exactly one
    check: Check | None = None


def _model(revision: str) -> dict[str, Element]:
    amended = revision == "2020"
    axis = Element(
        [
            ("AxisType", 1, 1),
            ("DataType", 1 if amended else 0, 1),
            ("Increment", 1 if amended else 0, 1),
            ("Offset", 0, 1),
        ]
    )
    return {
        "ISO5436_2": Element(
            [
                ("Record1", 1, 1),
                ("Record2", 0, 1),
                ("Record3", 1, 1),
                ("Record4", 1, 1),
                ("VendorSpecificID", 0, None if amended else 1),
            ]
        ),
        "Record1": Element([("Revision", 1, 1), ("FeatureType", 1, 1), ("Axes", 1, 1)]),
        "Revision": Element(check=_text),
        "FeatureType": Element(check=_enum("PRF", "SUR", "PCL")),
        "Axes": Element([("CX", 1, 1), ("CY", 1, 1), ("CZ", 1, 1), ("Rotation", 0, 1)]),
        "CX": axis,
        "CY": axis,
        "CZ": axis,
        "AxisType": Element(check=_enum("A", "I")),
        "DataType": Element(check=_enum("I", "L", "F", "D")),
        "Increment": Element(check=_double),
        "Offset": Element(check=_double),
        "Rotation": Element([(f"r{i}{j}", 1, 1) for i in (1, 2, 3) for j in (1, 2, 3)]),
        **{f"r{i}{j}": Element(check=_rotation) for i in (1, 2, 3) for j in (1, 2, 3)},
        "Record2": Element(
            [
                ("Date", 1, 1),
                ("Creator", 0, 1),
                ("Instrument", 1, 1),
                ("CalibrationDate", 0 if amended else 1, 1),
                ("ProbingSystem", 1, 1),
                ("Comment", 0, 1),
            ]
        ),
        "Date": Element(check=_datetime),
        "CalibrationDate": Element(check=_datetime),
        "Creator": Element(check=_text),
        "Comment": Element(check=_text),
        "Instrument": Element(
            [("Manufacturer", 1, 1), ("Model", 1, 1), ("Serial", 1, 1), ("Version", 1, 1)]
        ),
        "Manufacturer": Element(check=_text),
        "Model": Element(check=_text),
        "Serial": Element(check=_text),
        "Version": Element(check=_text),
        "ProbingSystem": Element([("Type", 1, 1), ("Identification", 1, 1)]),
        "Type": Element(check=_enum("Contacting", "NonContacting", "Software")),
        "Identification": Element(check=_text),
        "Record3": Element(
            choices=[("MatrixDimension", "ListDimension"), ("DataLink", "DataList")]
        ),
        "MatrixDimension": Element([("SizeX", 1, 1), ("SizeY", 1, 1), ("SizeZ", 1, 1)]),
        "SizeX": Element(check=_unsigned),
        "SizeY": Element(check=_unsigned),
        "SizeZ": Element(check=_unsigned),
        "ListDimension": Element(check=_unsigned),
        "DataLink": Element(
            [
                ("PointDataLink", 1, 1),
                ("MD5ChecksumPointData", 1, 1),
                ("ValidPointsLink", 0, 1),
                ("MD5ChecksumValidPoints", 0, 1),
            ]
        ),
        "PointDataLink": Element(check=_text),
        "ValidPointsLink": Element(check=_text),
        "MD5ChecksumPointData": Element(check=_hex),
        "MD5ChecksumValidPoints": Element(check=_hex),
        "DataList": Element([("Datum", 1, None)]),
        "Datum": Element(check=_datum),
        "Record4": Element([("ChecksumFile", 1, 1)]),
        "ChecksumFile": Element(check=_text),
        "VendorSpecificID": Element(check=_text),
    }


def _datum(text: str) -> bool:
    number = r"(-|\+)?(\d*\.?\d+)((e|E)(-|\+)?\d{1,4})?"
    return re.fullmatch(rf"({number})?(;{number})*", " ".join(text.split())) is not None


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


class Structure:
    """Validate a main.xml against the content model of one revision; ``errors`` says why not."""

    def __init__(self, revision: str) -> None:
        self.model = _model(revision)

    def errors(self, xml: bytes | str) -> list[str]:
        root = ET.fromstring(xml)
        if root.tag != "{http://www.opengps.eu/2008/ISO5436_2}ISO5436_2":
            return [f"root element {root.tag}"]
        found: list[str] = []
        self._visit(root, "ISO5436_2", found)
        return found

    def _visit(self, node: ET.Element, name: str, found: list[str]) -> None:
        spec = self.model[name]
        children = list(node)
        for child in children:
            if "}" in child.tag:
                found.append(f"{name}: child {child.tag} must be unqualified")
        names = [_local(c.tag) for c in children]
        if spec.check is not None:
            if children:
                found.append(f"{name} has child elements")
            elif not spec.check(node.text or ""):
                found.append(f"{name} has the invalid value {node.text!r}")
            return
        if spec.choices:
            position = 0
            for group in spec.choices:
                if position < len(names) and names[position] in group:
                    position += 1
                else:
                    found.append(f"{name}: expected one of {group} at position {position}")
            if position != len(names):
                found.append(f"{name}: unexpected {names[position:]}")
        else:
            position = 0
            for child_name, low, high in spec.children:
                count = 0
                while position < len(names) and names[position] == child_name:
                    position += 1
                    count += 1
                if count < low or (high is not None and count > high):
                    found.append(f"{name}: {child_name} occurs {count} times")
            if position != len(names):
                found.append(f"{name}: unexpected or misplaced {names[position]}")
            if name == "DataLink" and names.count("ValidPointsLink") != names.count(
                "MD5ChecksumValidPoints"
            ):  # the optional pair is a sequence: both or neither
                found.append("DataLink: ValidPointsLink and MD5ChecksumValidPoints go together")
        for child, child_name in zip(children, names, strict=True):
            if child_name in self.model:
                self._visit(child, child_name, found)


STRUCTURE = {revision: Structure(revision) for revision in ("2007", "2020")}

# honed 0.1's int16 profile with a missing point (issue 17: "integer files with missing points
# fail the ISO 5436-2 schema").
OLD_HONED_INT16 = (
    b'<?xml version="1.0" encoding="UTF-8"?>\n<p:ISO5436_2 xmlns:p="http://www.opengps.eu/2008/'
    b'ISO5436_2"><Record1><Revision>ISO5436 - 2000</Revision><FeatureType>PRF</FeatureType>'
    b"<Axes><CX><AxisType>I</AxisType><Increment>9.9999999999999995e-07</Increment><Offset>0"
    b"</Offset></CX><CY><AxisType>I</AxisType><Increment>9.9999999999999995e-07</Increment>"
    b"<Offset>0</Offset></CY><CZ><AxisType>A</AxisType><DataType>I</DataType><Increment>"
    b"1.5259487586406846e-11</Increment><Offset>1.5e-06</Offset></CZ></Axes></Record1><Record2>"
    b"<Date>2026-12-15T01:15:59+00:00</Date><Creator>honed</Creator><Instrument><Manufacturer>"
    b"unknown</Manufacturer><Model>unknown</Model><Serial>unknown</Serial><Version>unknown"
    b"</Version></Instrument><CalibrationDate>2026-12-15T01:15:59+00:00</CalibrationDate>"
    b"<ProbingSystem><Type>NonContacting</Type><Identification>unknown</Identification>"
    b"</ProbingSystem><Comment></Comment></Record2><Record3><MatrixDimension><SizeX>3</SizeX>"
    b"<SizeY>1</SizeY><SizeZ>1</SizeZ></MatrixDimension><DataLink><PointDataLink>"
    b"bindata/data.bin</PointDataLink><MD5ChecksumPointData>4d40687da8bec229c6d4ba9f5c635f56"
    b"</MD5ChecksumPointData><ValidPointsLink>bindata/valid.bin</ValidPointsLink></DataLink>"
    b"</Record3><Record4><ChecksumFile>md5checksum.hex</ChecksumFile></Record4></p:ISO5436_2>\n"
)


def _outputs(folder: Path) -> dict[tuple[str, str, str, bool], bytes]:
    """main.xml of honed's output for every feature, data type, revision, with/without gaps."""
    x = np.arange(40) * 0.5
    uneven = np.cumsum(np.linspace(0.1, 0.3, 40))
    out = {}
    for feature in ("profile", "uneven", "surface"):
        for dtype in "DFIL":
            for revision in ("2007", "2020"):
                for missing in (False, True):
                    z = np.sin(x)
                    if missing:
                        z[5] = np.nan
                    data = (
                        make_surface(z.reshape(5, 8), dx=0.5, dy=0.5)
                        if feature == "surface"
                        else make_profile(uneven if feature == "uneven" else x, z)
                    )
                    name = f"{feature}{dtype}{revision}{missing}.x3p"
                    path = write_x3p(folder / name, data, data_type=dtype, revision=revision)
                    with zipfile.ZipFile(path) as archive:
                        out[(feature, dtype, revision, missing)] = archive.read("main.xml")
    return out


@pytest.fixture(scope="module")
def outputs(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str, str, bool], bytes]:
    return _outputs(tmp_path_factory.mktemp("x3p_schema"))


def test_honed_output_follows_the_schema(outputs: dict[tuple[str, str, str, bool], bytes]) -> None:
    assert len(outputs) == 3 * 4 * 2 * 2
    for (feature, dtype, revision, missing), xml in outputs.items():
        assert STRUCTURE[revision].errors(xml) == [], (feature, dtype, revision, missing)
        if dtype in "IL" and missing:
            assert b"<MD5ChecksumValidPoints>" in xml


def _drop(xml: bytes, element: bytes) -> bytes:
    return re.sub(rb"\s*<" + element + rb">[^<]*</" + element + rb">", b"", xml, count=1)


def _controls(outputs: dict[tuple[str, str, str, bool], bytes]) -> dict[str, tuple[str, bytes]]:
    """Invalid documents and the revision whose schema rejects each."""
    amended = outputs[("surface", "I", "2020", True)]
    first = outputs[("surface", "I", "2007", True)]
    return {
        "honed 0.1 valid points without checksum": ("2007", OLD_HONED_INT16),
        "no MD5ChecksumValidPoints": ("2020", _drop(amended, b"MD5ChecksumValidPoints")),
        "no z Increment (2020)": ("2020", _drop(amended, b"Increment")),
        "no CalibrationDate (2007)": ("2007", outputs[("surface", "D", "2020", False)]),
        "CalibrationDate removed (2007)": ("2007", _drop(first, b"CalibrationDate")),
        "bad data type": ("2020", amended.replace(b"<DataType>I<", b"<DataType>Q<")),
        "negative size": ("2007", first.replace(b"<SizeX>8<", b"<SizeX>-8<")),
        "misplaced Offset": (
            "2020",
            amended.replace(
                b"<AxisType>I</AxisType>", b"<Offset>0</Offset><AxisType>I</AxisType>", 1
            ),
        ),
        "checksum not hex": (
            "2007",
            first.replace(b"<MD5ChecksumPointData>", b"<MD5ChecksumPointData>zz"),
        ),
    }


def test_structure_rejects_what_the_schema_rejects(
    outputs: dict[tuple[str, str, str, bool], bytes],
) -> None:
    for name, (revision, xml) in _controls(outputs).items():
        assert STRUCTURE[revision].errors(xml), name
    # The first revision's file is also valid in 2020, except where 2020 is stricter: honed
    # 0.1 wrote no DataType for its incremental axes.
    assert STRUCTURE["2020"].errors(outputs[("profile", "D", "2007", False)]) == []
    assert any("DataType" in e for e in STRUCTURE["2020"].errors(OLD_HONED_INT16))


def check_official_schema(xsd_dir: Path) -> list[str]:
    """Validate every output and control against the official schemas (a manual check).

    The official schemas are LGPL and not vendored, so this is not a test that CI runs (it
    could only skip there): run ``python -m tests.unit.test_io_x3p_schema DIR`` with DIR
    holding ``iso5436_2_2007.xsd`` and ``iso5436_2_2020.xsd`` (docs/x3p.md says where they come
    from).  Returns the problems found; empty when all outputs are valid and all controls
    rejected.
    """
    import tempfile

    import xmlschema  # dev tool for this manual check (MIT)

    schemas = {
        r: xmlschema.XMLSchema(Path(xsd_dir, f"iso5436_2_{r}.xsd")) for r in ("2007", "2020")
    }
    problems = []
    with tempfile.TemporaryDirectory() as tmp:
        outputs = _outputs(Path(tmp))
    for key, xml in outputs.items():
        errors = [str(e.reason) for e in schemas[key[2]].iter_errors(xml.decode())]
        if errors:
            problems.append(f"{key}: {errors}")
    for name, (revision, xml) in _controls(outputs).items():
        if schemas[revision].is_valid(xml.decode()):
            problems.append(f"control {name!r} is valid against the {revision} schema")
    return problems


if __name__ == "__main__":  # pragma: no cover - the manual check above
    import sys

    found = check_official_schema(Path(sys.argv[1]))
    print("\n".join(found) or "all 48 outputs valid, all 9 controls rejected")
    sys.exit(1 if found else 0)

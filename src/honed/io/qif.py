"""QIF 3.0 export: the PLT probe with its calibration, and edge-radius results (ANSI/DMSC QIF 3.0).

One function, :func:`build_qif`, writes what it is given into one QIF 3.0 document
(``QIFDocument``, namespace ``http://qifstandards.org/xsd/qif3``):

- the probe (:func:`build_qif` with ``calibration=``): ``MeasurementResources`` with the CMM as a
  ``CartesianCMM`` carrying the calibration record (``Calibrations/Calibration``: the
  calibration master -- the artifact -- with its serial number, the temperatures, the
  calibration and expiration dates) and referencing the probe, a
  ``ToolWithLaserTriangulationSensor`` whose ``LaserTriangulationSensor`` is the PLT probe
  (QIF's type for a laser sensor working by triangulation; ``Repeatability`` = σ_γ).  The
  calibrated transform is a document ``Transforms/Transform``: ``Origin`` = t, the rotation's
  ``ZDirection`` = a/|a| (the beam), with t, a, |a|, their standard and expanded uncertainties,
  k and the level as ``Attributes`` (QIF has no element for a probe's scale or for per-axis
  uncertainties of a transform, so they travel as named attributes);
- edge-radius results (``edge_records=``, plain dicts with the DESIGN.md keys ``file,
  radius_um, radius_stderr_um, ...``): a ``RadiusCharacteristicDefinition`` "hone radius" (with
  the tolerance when given), its nominal, one ``RadiusCharacteristicItem`` per record and, in
  ``Results``, one ``RadiusCharacteristicMeasurement`` per record with its ``Value`` in mm,
  ``combinedUncertainty`` = the radius' standard uncertainty and a PASS/FAIL status against the
  tolerance (``NOT_ANALYZED`` without one); the form factors go along as attributes.

XML is built with lxml (element by element, never by string concatenation) and read back only
with a parser that resolves no entities and loads nothing from the network.  The QIF schema
itself is not shipped: :func:`validate_qif` validates against a local copy of the official XSD
set (QIFApplications/ and QIFLibrary/ as DMSC distributes them, plus W3C's
xmldsig-core-schema.xsd), found in ``schema_dir`` or ``$HONED_QIF_XSD``.

References
----------
ANSI/DMSC QIF 3.0-2018, *Quality Information Framework (QIF) -- An Integrated Model for
Manufacturing Quality Information*, Digital Metrology Standards Consortium.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from honed.errors import InputError
from honed.io._guard import regular_file

__all__ = [
    "QIF_NAMESPACE",
    "build_qif",
    "load_qif_schema",
    "read_qif",
    "validate_qif",
    "write_qif",
]

QIF_NAMESPACE = "http://qifstandards.org/xsd/qif3"
_DSIG_URL = "http://www.w3.org/TR/2002/REC-xmldsig-core-20020212/xmldsig-core-schema.xsd"
_Q = "{" + QIF_NAMESPACE + "}"
#: Largest QIF file :func:`read_qif` parses.
MAX_QIF_BYTES = 64 * 2**20


def _etree() -> Any:
    try:
        from lxml import etree
    except ImportError:  # pragma: no cover - lxml is a dependency
        raise InputError("QIF export needs lxml: pip install lxml") from None
    return etree


def _num(value: float) -> str:
    """A decimal for xs:decimal / xs:double (repr: round-trips, no exponent for decimals)."""
    x = float(value)
    if not math.isfinite(x):
        raise InputError(f"cannot write a non-finite number ({value!r}) to QIF")
    text = np.format_float_positional(x, unique=True, trim="-")
    return text


def _vec(values: Any) -> str:
    return " ".join(_num(v) for v in np.asarray(values, dtype=float).ravel())


class _Ids:
    def __init__(self) -> None:
        self.last = 0

    def next(self) -> str:
        self.last += 1
        return str(self.last)


def _sub(parent: Any, tag: str, text: str | None = None, **attrib: str) -> Any:
    el = _etree().SubElement(parent, _Q + tag, {k: v for k, v in attrib.items()})
    if text is not None:
        el.text = text
    return el


def _attributes(parent: Any, items: Sequence[tuple[str, str, Any]]) -> None:
    """QIF ``Attributes``: (kind, name, value) with kind D1, D3 or Str."""
    if not items:
        return
    attrs = _sub(parent, "Attributes", n=str(len(items)))
    for kind, name, value in items:
        if kind == "D1":
            _sub(attrs, "AttributeD1", name=name, value=_num(value))
        elif kind == "D3":
            _sub(attrs, "AttributeD3", name=name, value=_vec(value))
        else:
            _sub(attrs, "AttributeStr", name=name, value=str(value))


def _iso(value: _dt.datetime | str | None, *, name: str) -> str:
    if value is None:
        return _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()
    if isinstance(value, _dt.datetime):
        return value.replace(microsecond=0).isoformat()
    try:
        return _dt.datetime.fromisoformat(str(value)).isoformat()
    except ValueError:
        raise InputError(
            f"{name}={value!r} is not an ISO 8601 date and time (e.g. 2026-03-01T14:05:00+01:00)"
        ) from None


def _beam_rotation(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    z = a / np.linalg.norm(a)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = helper - (helper @ z) * z
    x /= np.linalg.norm(x)
    return x, np.cross(z, x), z


def build_qif(
    *,
    calibration: Any = None,
    budget: Any = None,
    record: Any = None,
    edge_records: Sequence[Mapping[str, Any]] | None = None,
    meta: Mapping[str, Any] | None = None,
    calibration_date: _dt.datetime | str | None = None,
    expiration_date: _dt.datetime | str | None = None,
    validity_days: float = 365.0,
    temperatures_c: Sequence[float] = (),
    master_serial: str | None = None,
    master_description: str = "polyhedron calibration artifact (Smith & Zheng, Sec. 9)",
    tolerance_um: tuple[float, float] | None = None,
    nominal_um: float | None = None,
    created: _dt.datetime | str | None = None,
    qpid: str | None = None,
) -> Any:
    """A QIF 3.0 document (an lxml ElementTree) of a probe calibration and/or edge radii.

    Parameters
    ----------
    calibration : ProbeCalibration, optional
        The PLT calibration (:func:`honed.probe.calibrate_probe`).
    budget : CalibrationBudget, optional
        Its GUM budget (:func:`honed.probe.metrology.budget_calibration`): U of t and |a|;
        without it, 2 × the fit's standard errors (the document says which).
    record : QualificationRecord, optional
        The qualification record: its identifiers, date and verdict are used.
    edge_records : sequence of mapping, optional
        Edge-radius results with the DESIGN.md keys (``file``, ``radius_um``,
        ``radius_stderr_um``, ``wedge_angle_deg``, ``delta_r_um``, ``s_gamma_um``,
        ``s_alpha_um``, ``k_factor``, ``fit_rms_um``, ``n_points``, ``converged``).
    meta : mapping, optional
        Identifiers (``probe``, ``cmm``, ``artifact``, ``operator``, ``probe_serial``,
        ``cmm_serial``); default those of ``record``.
    calibration_date, expiration_date : datetime or str, optional
        ISO 8601; default the record's date (or now) and that plus ``validity_days``.
    validity_days : float
        Days the calibration is valid when no expiration date is given.
    temperatures_c : sequence of float
        Temperatures recorded during the calibration [°C].
    master_serial : str, optional
        Serial number of the calibration master (default ``meta["artifact"]``).
    master_description : str
        Description of the master.
    tolerance_um : (float, float), optional
        Lower and upper limit of the hone radius [µm] (PASS/FAIL per record).
    nominal_um : float, optional
        Nominal hone radius [µm].
    created : datetime or str, optional
        Document time (default the record's, else now).
    qpid : str, optional
        The document's QIF persistent id (a UUID; default a new random one).

    Returns
    -------
    lxml.etree._ElementTree

    Raises
    ------
    InputError
        Nothing to write, an edge record without ``radius_um``, bad dates or tolerance.

    Examples
    --------
    >>> tree = build_qif(edge_records=[{"file": "a.csv", "radius_um": 31.2, "radius_stderr_um": 0.4}],
    ...                  tolerance_um=(25.0, 35.0), created="2026-03-01T12:00:00+00:00")
    >>> tree.getroot().tag
    '{http://qifstandards.org/xsd/qif3}QIFDocument'
    """
    if calibration is None and not edge_records:
        raise InputError("nothing to write to QIF: give a calibration, edge_records or both")
    etree = _etree()
    ids = _Ids()
    meta_all: dict[str, Any] = dict(record.identifiers) if record is not None else {}
    meta_all.update({k: v for k, v in (meta or {}).items()})
    when = _iso(created if created is not None else (record.created if record is not None else None), name="created")  # fmt: skip
    root = etree.Element(_Q + "QIFDocument", nsmap={None: QIF_NAMESPACE}, versionQIF="3.0.0")
    _sub(root, "QPId", qpid or str(uuid.uuid4()))
    header = _sub(root, "Header")
    app = _sub(header, "Application")
    import honed

    _sub(app, "Name", f"honed {honed.__version__}")
    if meta_all.get("operator"):
        author = _sub(header, "Author")
        _sub(author, "Name", str(meta_all["operator"]))
    parts = []
    if calibration is not None:
        parts.append("PLT probe calibration (Smith & Zheng, J. Manuf. Sci. Eng. 122, 2000)")
    if edge_records:
        parts.append(f"{len(edge_records)} hone (edge) radius results")
    _sub(header, "Description", "; ".join(parts))
    if edge_records:
        standards = _sub(root, "StandardsDefinitions", n="1")
        standard_id = ids.next()
        std = _sub(standards, "Standard", id=standard_id)
        org = _sub(std, "Organization")
        _sub(org, "StandardsOrganizationEnum", "ISO")
        _sub(std, "Designator", "1101")
        _sub(std, "Year", "2017")
        _sub(
            std, "Description", "hone radius as measured by a line-arc-line fit of the edge profile"
        )
    units = _sub(_sub(root, "FileUnits"), "PrimaryUnits")
    ang = _sub(units, "AngularUnit")
    _sub(ang, "SIUnitName", "radian")
    _sub(ang, "UnitName", "degree")
    _sub(_sub(ang, "UnitConversion"), "Factor", _num(math.pi / 180.0))
    lin = _sub(units, "LinearUnit")
    _sub(lin, "SIUnitName", "meter")
    _sub(lin, "UnitName", "mm")
    _sub(_sub(lin, "UnitConversion"), "Factor", "0.001")
    temp = _sub(units, "TemperatureUnit")
    _sub(temp, "SIUnitName", "kelvin")
    _sub(temp, "UnitName", "celsius")
    conv = _sub(temp, "UnitConversion")
    _sub(conv, "Factor", "1")
    _sub(conv, "Offset", "273.15")
    if calibration is not None:
        _probe(root, ids, calibration, budget, record, meta_all, when,
               calibration_date, expiration_date, validity_days, temperatures_c,
               master_serial, master_description)  # fmt: skip
    if edge_records:
        _edges(root, ids, standard_id, edge_records, tolerance_um, nominal_um, when)
    root.set("idMax", str(ids.last))
    return etree.ElementTree(root)


def _probe(root: Any, ids: _Ids, cal: Any, budget: Any, record: Any, meta: Mapping[str, Any],
           when: str, calibration_date: Any, expiration_date: Any, validity_days: float,
           temperatures_c: Sequence[float], master_serial: str | None,
           master_description: str) -> None:  # fmt: skip
    t = np.asarray(cal.t, dtype=float)
    a = np.asarray(cal.a, dtype=float)
    if budget is not None:
        u_t = np.array([budget.budgets[q].combined_uncertainty for q in ("tx", "ty", "tz")])
        u_a = np.array([budget.budgets[q].combined_uncertainty for q in ("ax", "ay", "az")])
        u_scale = budget.budgets["scale"].combined_uncertainty
        k = budget.budgets["tx"].coverage_factor
        level = budget.level
        basis = "GUM budget with Type B terms (honed.probe.metrology.budget_calibration)"
    else:
        u_t, u_a, u_scale = np.asarray(cal.t_stderr), np.asarray(cal.a_stderr), cal.scale_stderr
        k, level, basis = 2.0, 0.95, "Type A standard errors of the least-squares fit only"
    transforms = _sub(root, "Transforms", n="1")
    transform_id = ids.next()
    tr = _sub(transforms, "Transform", id=transform_id)
    x, y, z = _beam_rotation(a)
    rot = _sub(tr, "Rotation")
    _sub(rot, "XDirection", _vec(x))
    _sub(rot, "YDirection", _vec(y))
    _sub(rot, "ZDirection", _vec(z))
    _sub(tr, "Origin", _vec(t))
    _attributes(
        tr,
        [
            ("D3", "t_mm", t),
            ("D3", "u_t_mm", u_t),
            ("D3", "U_t_mm", k * u_t),
            ("D3", "a", a),
            ("D3", "u_a", u_a),
            ("D3", "U_a", k * u_a),
            ("D1", "scale", cal.scale),
            ("D1", "u_scale", u_scale),
            ("D1", "U_scale", k * u_scale),
            ("D1", "coverage_factor", k),
            ("D1", "level", level),
            ("D1", "gamma_reference_mm", cal.gamma_reference),
            ("D1", "residual_rms_mm", cal.residual_rms),
            ("D1", "condition_number", cal.condition_number),
            ("Str", "model", "P = P_q + t + (gamma - gamma_reference) a (Smith & Zheng, Eq. 2)"),
            ("Str", "uncertainty_basis", basis),
            ("Str", "method", cal.method),
        ],
    )
    _sub(tr, "Name", "PLT probe: origin t, Z along the beam a/|a|")
    resources = _sub(root, "MeasurementResources")
    version = _sub(resources, "Version")
    _sub(version, "TimeCreated", when)
    devices = _sub(resources, "MeasurementDevices", n="1")
    cmm_id = ids.next()
    cmm = _sub(devices, "CartesianCMM", id=cmm_id)
    _sub(cmm, "Name", str(meta.get("cmm") or "CMM"))
    _sub(cmm, "Description", "CMM carrying the PLT probe; its calibration record is the probe's")
    if meta.get("cmm_serial"):
        _sub(cmm, "SerialNumber", str(meta["cmm_serial"]))
    cal_date = _iso(
        calibration_date if calibration_date is not None else when, name="calibration_date"
    )
    if expiration_date is None:
        start = _dt.datetime.fromisoformat(cal_date)
        exp_date = (start + _dt.timedelta(days=float(validity_days))).isoformat()
    else:
        exp_date = _iso(expiration_date, name="expiration_date")
    calibrations = _sub(cmm, "Calibrations", n="1")
    calib = _sub(calibrations, "Calibration")
    master = _sub(calib, "CalibrationMaster")
    _sub(master, "SerialNumber", str(master_serial or meta.get("artifact") or "unknown"))
    _sub(master, "Description", master_description)
    temps = [float(v) for v in temperatures_c]
    if temps:
        tlist = _sub(calib, "Temperatures", n=str(len(temps)))
        for value in temps:
            entry = _sub(tlist, "Temperature")
            _sub(entry, "Temperature", _num(value), temperatureUnit="celsius")
    _sub(calib, "CalibrationDate", cal_date)
    _sub(calib, "ExpirationDate", exp_date)
    tool_id = ids.next()
    tool_ids = _sub(cmm, "ToolIds", n="1")
    _sub(tool_ids, "Id", tool_id)
    tools = _sub(resources, "Tools", n="1")
    tool = _sub(tools, "ToolWithLaserTriangulationSensor", id=tool_id)
    _sub(tool, "Name", str(meta.get("probe") or "PLT probe"))
    _sub(
        tool,
        "Description",
        f"point laser triangulation probe; calibrated transform id {transform_id}",
    )
    if meta.get("probe_serial"):
        _sub(tool, "SerialNumber", str(meta["probe_serial"]))
    extra = [("Str", "calibrated_transform_id", transform_id)]
    if record is not None:
        extra += [
            ("Str", "qualification_verdict", record.verdict),
            ("Str", "record_created", record.created),
        ]
    _attributes(tool, extra)
    sensor = _sub(tool, "LaserTriangulationSensor", id=ids.next())
    _sub(sensor, "Name", str(meta.get("probe") or "PLT probe"))
    sigma = getattr(budget, "sigma_gamma", None)
    if sigma is not None and math.isfinite(sigma):
        _sub(sensor, "Repeatability", _num(sigma), linearUnit="mm")


def _edges(root: Any, ids: _Ids, standard_id: str, records: Sequence[Mapping[str, Any]],
           tolerance_um: tuple[float, float] | None, nominal_um: float | None, when: str) -> None:  # fmt: skip
    if tolerance_um is not None:
        try:
            lsl, usl = (float(v) for v in tolerance_um)
        except (TypeError, ValueError):
            raise InputError(
                f"tolerance_um must be (lower, upper) in µm; got {tolerance_um!r}"
            ) from None
        if not (math.isfinite(lsl) and math.isfinite(usl) and lsl < usl):
            raise InputError(
                f"tolerance_um must have lower < upper, both finite [µm]; got {tolerance_um!r}"
            )
    rows: list[tuple[Mapping[str, Any], float | None]] = []
    for i, rec in enumerate(records):
        if "radius_um" not in rec:
            raise InputError(
                f"edge record {i + 1} has no 'radius_um'; give the DESIGN.md keys (file, radius_um, ...)"
            )
        r = rec["radius_um"]
        if r is None or not math.isfinite(float(r)):
            rows.append((rec, None))
        else:
            rows.append((rec, float(r)))
    chars = _sub(root, "Characteristics")
    _sub(chars, "FormalStandardId", standard_id)
    definitions = _sub(chars, "CharacteristicDefinitions", n="1")
    def_id = ids.next()
    definition = _sub(definitions, "RadiusCharacteristicDefinition", id=def_id)
    _sub(definition, "Name", "hone radius")
    if tolerance_um is not None:
        tol = _sub(definition, "Tolerance")
        _sub(tol, "MaxValue", _num(usl / 1000.0), linearUnit="mm")
        _sub(tol, "MinValue", _num(lsl / 1000.0), linearUnit="mm")
        _sub(tol, "DefinedAsLimit", "true")
    else:
        _sub(definition, "NonTolerance", "MEASURED")
    nominals = _sub(chars, "CharacteristicNominals", n="1")
    nom_id = ids.next()
    nominal = _sub(nominals, "RadiusCharacteristicNominal", id=nom_id)
    _sub(nominal, "CharacteristicDefinitionId", def_id)
    _sub(nominal, "Name", "hone radius")
    if nominal_um is not None:
        _sub(nominal, "TargetValue", _num(float(nominal_um) / 1000.0), linearUnit="mm")
    items = _sub(chars, "CharacteristicItems", n=str(len(rows)))
    item_ids = []
    for i, (rec, _) in enumerate(rows):
        item_id = ids.next()
        item_ids.append(item_id)
        item = _sub(items, "RadiusCharacteristicItem", id=item_id)
        _sub(
            item,
            "Name",
            str(rec.get("file") or f"edge {i + 1}").replace(" ", "_") or f"edge_{i + 1}",
        )
        _sub(item, "CharacteristicNominalId", nom_id)
    results = _sub(root, "Results")
    rset = _sub(results, "MeasurementResultsSet", n="1")
    mres = _sub(rset, "MeasurementResults", id=ids.next())
    measured = _sub(mres, "MeasuredCharacteristics")
    measurements = _sub(measured, "CharacteristicMeasurements", n=str(len(rows)))
    statuses = []
    for (rec, r), item_id in zip(rows, item_ids, strict=True):
        meas = _sub(measurements, "RadiusCharacteristicMeasurement", id=ids.next())
        numeric = [
            (key, rec.get(key))
            for key in (
                "wedge_angle_deg",
                "delta_r_um",
                "s_gamma_um",
                "s_alpha_um",
                "k_factor",
                "fit_rms_um",
                "n_points",
            )  # fmt: skip
        ]
        attrs: list[tuple[str, str, Any]] = [
            ("D1", key, float(v)) for key, v in numeric if v is not None and math.isfinite(float(v))
        ]
        if rec.get("file"):
            attrs.append(("Str", "file", str(rec["file"])))
        if "converged" in rec:
            attrs.append(("Str", "converged", "true" if rec["converged"] else "false"))
        _attributes(meas, attrs)
        status = _sub(meas, "Status")
        if r is None:
            code = "INDETERMINATE"
        elif tolerance_um is None:
            code = "NOT_ANALYZED"
        else:
            code = "PASS" if lsl <= r <= usl else "FAIL"
        statuses.append(code)
        _sub(status, "CharacteristicStatusEnum", code)
        _sub(meas, "CharacteristicItemId", item_id)
        _sub(meas, "TimeStamp", when)
        if r is not None:
            u = rec.get("radius_stderr_um")
            extra = {}
            if u is not None and math.isfinite(float(u)) and float(u) >= 0:
                extra["combinedUncertainty"] = _num(float(u) / 1000.0)
            _sub(meas, "Value", _num(r / 1000.0), linearUnit="mm", **extra)
    overall = (
        "FAIL"
        if "FAIL" in statuses
        else ("PASS" if statuses and all(s == "PASS" for s in statuses) else "NOT_CALCULATED")
    )
    _sub(_sub(mres, "InspectionStatus"), "InspectionStatusEnum", overall)


def write_qif(path: str | os.PathLike[str], tree: Any) -> Path:
    """Write a document from :func:`build_qif` atomically (UTF-8, XML declaration)."""
    from honed.io.atomic import atomic_path

    target = Path(path)
    data = _etree().tostring(tree, xml_declaration=True, encoding="UTF-8", pretty_print=True)
    with atomic_path(target) as tmp:
        Path(tmp).write_bytes(data)
    return target


def _safe_parser(**extra: Any) -> Any:
    etree = _etree()
    return etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False,
                           huge_tree=False, **extra)  # fmt: skip


def read_qif(path: str | os.PathLike[str]) -> Any:
    """Parse a QIF file safely: no entity resolution, no DTD, no network, size-bounded."""
    p = regular_file(path, what="QIF", kind=".qif")  # a FIFO would block the read
    try:
        size = p.stat().st_size
        if size > MAX_QIF_BYTES:
            raise InputError(
                f"{p}: {size} bytes is above the {MAX_QIF_BYTES}-byte limit for a QIF file"
            )
        data = p.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read QIF file {str(p)!r} ({exc.strerror})") from None
    etree = _etree()
    try:
        return etree.ElementTree(etree.fromstring(data, _safe_parser()))
    except etree.XMLSyntaxError as exc:
        raise InputError(f"{p}: not well-formed XML ({exc})") from None


def _schema_dir(schema_dir: str | os.PathLike[str] | None) -> Path:
    where = schema_dir if schema_dir is not None else os.environ.get("HONED_QIF_XSD")
    if not where:
        raise InputError(
            "no QIF schema: give schema_dir or set HONED_QIF_XSD to a folder with "
            "QIFApplications/QIFDocument.xsd (the official QIF 3.0 XSD set, docs/metrology.md)"
        )
    path = Path(where)
    if not (path / "QIFApplications" / "QIFDocument.xsd").is_file():
        raise InputError(
            f"{path} holds no QIFApplications/QIFDocument.xsd; point it at the root of the QIF "
            "3.0 XSD set (docs/metrology.md)"
        )
    return path


#: The selector of QIFDocument.xsd's ``SensorIdKey`` as published in QIF 3.0, and as corrected.
#: Published, it selects every *child* of every tool (``Tools/t:*/t:*``), so the required
#: ``Name`` of any tool -- which has no ``id`` -- violates the key and no document with a
#: ``Tools`` element can be valid; the corrected schema in DMSC's own qif-community repository
#: (bindings/CPP-Kramer/schema/QIFDocument.xsd) selects the tools themselves (``Tools/t:*``).
SENSOR_KEY_PUBLISHED = "| t:MeasurementResources/t:Tools/t:*/t:*"
SENSOR_KEY_CORRECTED = "| t:MeasurementResources/t:Tools/t:*"


def load_qif_schema(
    schema_dir: str | os.PathLike[str] | None = None, *, correct_sensor_key: bool = True
) -> Any:
    """Compile the official QIF 3.0 XSD set (``QIFApplications/QIFDocument.xsd``) with lxml.

    The schema imports W3C's XML-signature schema by URL; it is taken from
    ``schema_dir/W3C/xmldsig-core-schema.xsd`` instead (nothing is fetched).  The schema files
    are parsed with no network access; only that signature schema's own internal entities are
    expanded.  With ``correct_sensor_key`` (default) the one known defect of the published
    QIFDocument.xsd is corrected in memory, as DMSC's corrected schema does (see
    :data:`SENSOR_KEY_PUBLISHED`); ``False`` compiles the files exactly as published.
    """
    etree = _etree()
    root = _schema_dir(schema_dir)
    dsig = root / "W3C" / "xmldsig-core-schema.xsd"

    class _Local(etree.Resolver):  # type: ignore[name-defined]
        def resolve(self, url: str, pubid: str, context: Any) -> Any:
            if url == _DSIG_URL:
                if not dsig.is_file():
                    raise InputError(
                        f"{dsig} is missing: QIFDocument.xsd imports W3C's xmldsig-core-schema.xsd; "
                        "put a copy there"
                    )
                return self.resolve_filename(str(dsig), context)
            return None

    parser = etree.XMLParser(no_network=True, load_dtd=False, resolve_entities="internal")
    parser.resolvers.add(_Local())
    main = root / "QIFApplications" / "QIFDocument.xsd"
    doc = etree.parse(str(main), parser)
    if correct_sensor_key:
        xs = "{http://www.w3.org/2001/XMLSchema}"
        for key in doc.getroot().iter(xs + "key"):
            if key.get("name") != "SensorIdKey":
                continue
            selector = key.find(xs + "selector")
            xpath = " ".join(selector.get("xpath").split())
            selector.set("xpath", xpath.replace(SENSOR_KEY_PUBLISHED, SENSOR_KEY_CORRECTED))
    return etree.XMLSchema(doc)


def validate_qif(
    document: Any, *, schema: Any = None, schema_dir: str | os.PathLike[str] | None = None
) -> list[str]:
    """Validate a QIF document (tree, or a path read by :func:`read_qif`) against QIF 3.0.

    Returns the list of schema errors (empty: valid); ``schema`` from :func:`load_qif_schema`
    (default: compiled from ``schema_dir`` / ``$HONED_QIF_XSD`` with the key corrected).
    """
    tree = read_qif(document) if isinstance(document, str | os.PathLike) else document
    xsd = schema if schema is not None else load_qif_schema(schema_dir)
    if xsd.validate(tree):
        return []
    return [f"line {e.line}: {e.message}" for e in xsd.error_log]

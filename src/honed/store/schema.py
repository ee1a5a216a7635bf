"""The store's tables (the head revision of the migrations), as SQLAlchemy Core tables.

One table per kind of record; every table has the same header columns:

- ``id`` -- integer primary key (``KIND:ID`` is a record's reference, ``edge:42``);
- ``key`` -- SHA-256 of (kind, input SHA-256, canonical options JSON), unique: recording the same
  input with the same options twice is one record;
- ``input_sha256``, ``options`` (JSON), ``honed_version``, ``recorded_at`` (UTC),
  ``measured_at`` (when the measurement was made, if known), ``meta`` (free-form JSON,
  ``--meta KEY=VALUE``) and ``result`` (the documented JSON of the workflow result).

Then the columns that queries filter and chart on, copied out of the result when it is recorded.
The migrations in ``migrations/versions`` build exactly these tables; a test compares them.
"""

from __future__ import annotations

from typing import Any

import sqlalchemy as sa

__all__ = [
    "CALIBRATIONS",
    "DOE_STUDIES",
    "EDGE_MEASUREMENTS",
    "KINDS",
    "METADATA",
    "TABLES",
    "VALIDATIONS",
]


class _JSONType(sa.types.TypeDecorator[Any]):
    """JSON columns: JSONB on PostgreSQL, JSON text elsewhere.

    The same column types as ``sa.JSON().with_variant(postgresql.JSONB(), "postgresql")``
    (the migrations' spelling), but the PostgreSQL dialect is imported only when a PostgreSQL
    database is used: importing it costs about 40 ms of every command's start-up.
    """

    impl = sa.JSON
    cache_ok = True

    def load_dialect_impl(self, dialect: Any) -> Any:
        if dialect.name == "postgresql":
            from sqlalchemy.dialects.postgresql import JSONB

            return dialect.type_descriptor(JSONB())
        return dialect.type_descriptor(sa.JSON())


#: JSON columns: JSONB on PostgreSQL, JSON text elsewhere.
JSONType = _JSONType()

METADATA = sa.MetaData()


def _header() -> list[sa.Column[object]]:
    return [
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("key", sa.String(64), nullable=False, unique=True),
        sa.Column("input_sha256", sa.String(64), nullable=False),
        sa.Column("options", JSONType, nullable=False),
        sa.Column("honed_version", sa.String(32), nullable=False),
        sa.Column("recorded_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("measured_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("meta", JSONType, nullable=True),
        sa.Column("result", JSONType, nullable=False),
    ]


CALIBRATIONS = sa.Table(
    "calibrations",
    METADATA,
    *_header(),
    sa.Column("probe", sa.String(200), nullable=False),
    sa.Column("cmm", sa.String(200)),
    sa.Column("artifact", sa.String(200)),
    sa.Column("operator", sa.String(200)),
    sa.Column("method", sa.String(50)),
    sa.Column("t_x", sa.Float),
    sa.Column("t_y", sa.Float),
    sa.Column("t_z", sa.Float),
    sa.Column("a_x", sa.Float),
    sa.Column("a_y", sa.Float),
    sa.Column("a_z", sa.Float),
    sa.Column("scale", sa.Float),
    sa.Column("residual_rms", sa.Float),
    sa.Column("n_points", sa.Integer),
    sa.Column("expanded_uncertainty", sa.Float),
    sa.Column("verdict", sa.String(50)),
    sa.Index("ix_calibrations_probe_measured", "probe", "measured_at"),
)

EDGE_MEASUREMENTS = sa.Table(
    "edge_measurements",
    METADATA,
    *_header(),
    sa.Column("file", sa.String(1000)),
    sa.Column("insert", sa.String(200)),
    sa.Column("edge", sa.String(200)),
    sa.Column("site", sa.String(200)),
    sa.Column("scan", sa.String(200)),
    sa.Column("lot", sa.String(200)),
    sa.Column("radius_um", sa.Float),
    sa.Column("radius_stderr_um", sa.Float),
    sa.Column("wedge_angle_deg", sa.Float),
    sa.Column("delta_r_um", sa.Float),
    sa.Column("s_gamma_um", sa.Float),
    sa.Column("s_alpha_um", sa.Float),
    sa.Column("k_factor", sa.Float),
    sa.Column("fit_rms_um", sa.Float),
    sa.Column("n_points", sa.Integer),
    sa.Column("converged", sa.Boolean),
    sa.Index("ix_edge_measurements_lot", "lot"),
    sa.Index("ix_edge_measurements_insert", "insert"),
)

DOE_STUDIES = sa.Table(
    "doe_studies",
    METADATA,
    *_header(),
    sa.Column("name", sa.String(200)),
    sa.Column("response", sa.String(200)),
    sa.Column("spec", JSONType),
    sa.Column("data", JSONType),
    sa.Column("fits", JSONType),
    sa.Column("optimum", JSONType),
)

#: ``honed probe validate``: a calibration checked against touch-probe reference planes (the
#: largest errors of the orthogonal plane fit, Smith & Zheng Eqs. 26-28).
VALIDATIONS = sa.Table(
    "validations",
    METADATA,
    *_header(),
    sa.Column("probe", sa.String(200), nullable=False),
    sa.Column("cmm", sa.String(200)),
    sa.Column("artifact", sa.String(200)),
    sa.Column("operator", sa.String(200)),
    sa.Column("calibration_sha256", sa.String(64)),
    sa.Column("n_facets", sa.Integer),
    sa.Column("n_points", sa.Integer),
    sa.Column("max_eps_n_rad", sa.Float),
    sa.Column("max_abs_eps_d", sa.Float),
    sa.Column("max_eps_r", sa.Float),
    sa.Column("verdict", sa.String(50)),
    sa.Index("ix_validations_probe_measured", "probe", "measured_at"),
)

#: Record kind -> table.
TABLES: dict[str, sa.Table] = {
    "calibration": CALIBRATIONS,
    "edge": EDGE_MEASUREMENTS,
    "doe": DOE_STUDIES,
    "validation": VALIDATIONS,
}
KINDS = tuple(TABLES)

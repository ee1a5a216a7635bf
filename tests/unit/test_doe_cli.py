"""honed doe design | fit | optimize | reproduce: outputs, JSON keys, one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from honed.io.doe import paper_spec_path, read_paper_table3

FACTORS = [
    "--factor",
    "v=10:38",
    "--factor",
    "f=0.04:0.22",
    "--factor",
    "d=0.25:1",
    "--factor",
    "alpha=-6:6",
    "--factor",
    "r=0.4:1.2",
]


@pytest.fixture
def table3(tmp_path: Path) -> Path:
    path = tmp_path / "t3.csv"
    read_paper_table3().to_csv(path, index=False)
    return path


def test_design_writes_csv_and_json(run, tmp_path: Path, capsys) -> None:
    target = tmp_path / "runs.csv"
    code, out, _ = run(
        [
            "doe",
            "design",
            *FACTORS,
            "--generator",
            "E=ABCD",
            "--center",
            "4",
            "--seed",
            "3",
            "-o",
            str(target),
            "--json",
        ]
    )
    assert code == 0
    data = json.loads(out)
    assert data["defining_relation"] == ["+ABCDE"] and data["resolution"] == 5
    assert data["units"]["factors"] == {n: "" for n in ("v", "f", "d", "alpha", "r")}
    lines = target.read_text().splitlines()
    assert lines[0] == "run,v,f,d,alpha,r,point_type" and len(lines) == 21
    code, out, _ = run(
        [
            "doe",
            "design",
            "--factor",
            "a=0:1",
            "--factor",
            "b=0:1",
            "--kind",
            "central-composite",
            "--alpha",
            "face",
        ]
    )
    assert code == 0 and "axial" in out
    code, out, _ = run(
        [
            "doe",
            "design",
            "--factor",
            "a=0:1",
            "--factor",
            "b=0:1",
            "--factor",
            "c=0:1",
            "--kind",
            "box-behnken",
        ]
    )
    assert code == 0 and out.count(",factorial") == 12


def test_fit_json_keys_match_design_md(run, table3: Path, capsys, tmp_path: Path) -> None:
    report = tmp_path / "fit.html"
    code, out, err = run(
        [
            "doe",
            "fit",
            str(table3),
            *FACTORS,
            "--response",
            "T",
            "--reduce",
            "0.05",
            "--json",
            "--report",
            str(report),
        ]
    )
    assert code == 0
    data = json.loads(out)
    assert {
        "response",
        "n_runs",
        "terms",
        "natural",
        "coded",
        "anova",
        "r_squared",
        "units",
    } <= set(data)
    assert set(data["terms"][0]) >= {"term", "coef_coded", "coef_natural", "stderr", "F", "p"}
    assert set(data["anova"]["lack_of_fit"]) == {"ss", "df", "ms", "F", "p"}
    assert [t["term"] for t in data["terms"]] == ["Intercept", "v", "f", "alpha", "r", "v:f"]
    assert data["natural"]["v:f"] == pytest.approx(0.5506, abs=1e-4)
    assert "warning: T: only 3 pure-error degrees of freedom" in err
    assert "<svg" in report.read_text()
    code, out, _ = run(
        ["doe", "fit", str(table3), *FACTORS, "--response", "DIMI", "--model", "v,f,v:f"]
    )
    assert code == 0 and "DIMI = " in out and "lack of fit" in out


def test_optimize_shipped_spec(run, capsys, tmp_path: Path) -> None:
    spec = tmp_path / "g4.toml"
    spec.write_text(paper_spec_path("IV").read_text())
    report = tmp_path / "opt.html"
    code, out, err = run(["doe", "optimize", str(spec), "--json", "--report", str(report)])
    assert code == 0, err
    data = json.loads(out)
    assert {"factors", "responses", "desirability", "overall", "alternatives", "units"} <= set(data)
    assert data["factors"] == {"v": 26.0, "f": 0.06, "d": 0.65, "alpha": 6.0, "r": 1.2}
    assert data["overall"] == pytest.approx(0.5154, abs=1e-4)
    assert "<svg" in report.read_text()


def test_reproduce_writes_markdown(run, capsys, tmp_path: Path) -> None:
    md = tmp_path / "repro.md"
    code, out, _ = run(["doe", "reproduce", "--markdown", str(md)])
    assert code == 0 and "Table 5" in out and md.read_text().rstrip() == out.rstrip()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["doe", "design"], "give at least one --factor"),
        (["doe", "design", "--factor", "v10:38"], "must look like NAME=LOW:HIGH"),
        (["doe", "design", "--factor", "v=38:10"], "LOW must be < HIGH"),
        (["doe", "design", "--factor", "v=1:2", "--factor", "v=1:3"], "given twice"),
        (["doe", "design", "--factor", "2v=1:2"], "letters, digits and _"),
        (
            ["doe", "design", "--factor", "a=0:1", "--factor", "b=0:1", "--kind", "taguchi"],
            "--kind 'taguchi' is not supported",
        ),
        (
            [
                "doe",
                "design",
                "--factor",
                "a=0:1",
                "--factor",
                "b=0:1",
                "--factor",
                "c=0:1",
                "--generator",
                "C=AZ",
            ],
            "'Z', which is not a factor letter",
        ),
        (
            [
                "doe",
                "design",
                "--factor",
                "a=0:1",
                "--factor",
                "b=0:1",
                "--factor",
                "c=0:1",
                "--kind",
                "box-behnken",
                "--generator",
                "C=AB",
            ],
            "--generator applies",
        ),
        (["doe", "fit", "missing.csv", "--factor", "a=0:1", "--response", "y"], "does not exist"),
        (["doe", "optimize", "missing.toml"], "does not exist"),
    ],
)
def test_bad_input_exits_1_with_one_message(run, args, message, capsys) -> None:
    code, out, err = run(args)
    assert code == 1
    assert err.startswith("error: ") and err.count("\n") == 1
    assert message in err
    assert "Traceback" not in err + out


def test_fit_errors(run, table3: Path, capsys) -> None:
    code, _, err = run(["doe", "fit", str(table3), *FACTORS])
    assert code == 1 and "--response NAME" in err
    code, _, err = run(["doe", "fit", str(table3), *FACTORS, "--response", "Tool"])
    assert code == 1 and "no column 'Tool'" in err
    code, _, err = run(
        ["doe", "fit", str(table3), *FACTORS, "--response", "T", "--model", "quadratic"]
    )
    assert code == 1 and "cannot determine 21 model terms" in err
    code, _, err = run(["doe", "fit", str(table3), *FACTORS, "--response", "T", "--model", "v,q"])
    assert code == 1 and "'q', which is not a factor" in err


def test_optimize_impossible_goal_exits_1(run, tmp_path: Path, capsys) -> None:
    text = (
        paper_spec_path("II")
        .read_text()
        .replace("low = 5.0\nhigh = 20.0", "low = 50.0\nhigh = 60.0")
    )
    spec = tmp_path / "bad.toml"
    spec.write_text(text)
    code, out, err = run(["doe", "optimize", str(spec)])
    assert code == 1
    assert "goal of response 'T' cannot be met inside the factor bounds" in err
    assert err.count("\n") == 1


# --- issue 12 item 6 and issue 11 items 1-3: the new verbs and options -------------------------

POINT = "v=20,f=0.1,d=0.5,alpha=0,r=0.8"


def test_predict_at_points_and_from_a_file(run, table3: Path, tmp_path: Path) -> None:
    args = [
        "doe",
        "predict",
        str(table3),
        *FACTORS,
        "--response",
        "T[min]",
        "--model",
        "v,f,alpha,r,v:f",
    ]
    code, out, err = run([*args, "--at", POINT, "--at", "v=30,f=0.05,d=0.5,alpha=3,r=1", "--json"])
    assert code == 0, err
    data = json.loads(out)
    assert len(data["points"]) == 2 and data["units"]["prediction_interval"] == "min"
    first = data["points"][0]
    assert first["prediction_interval"][0] < first["confidence_interval"][0] < first["mean"]
    points = tmp_path / "points.csv"
    points.write_text(
        "note;r;alpha;d;f;v\nfirst;0,8;0;0,5;0,1;20\n"
    )  # any order, ; and decimal commas
    code, out, _ = run([*args, "--points", str(points), "--json"])
    assert code == 0 and json.loads(out)["points"][0]["mean"] == pytest.approx(
        first["mean"], rel=1e-12
    )
    code, out, _ = run([*args, "--at", POINT])
    assert code == 0 and "T [min] predicted" in out and "95% PI low" in out
    code, _, err = run([*args, "--at", "v=20,f=0.1"])
    assert code == 1 and "the points lack 'd', 'alpha', 'r'; give every factor by name" in err
    code, _, err = run(args)
    assert code == 1 and "give the points with --at v=20,f=0.1,..." in err
    code, _, err = run([*args, "--at", "v=20,f"])
    assert code == 1 and "must list NAME=VALUE pairs" in err


def test_analyze_json_keys_match_design_md(run, tmp_path: Path) -> None:
    lines = ["a [m/min],b,y"]
    for a in (-1.0, 0.0, 1.0):
        for b in (-1.0, 0.0, 1.0):
            lines.append(
                f"{20 + 10 * a},{0.2 + 0.1 * b},{10 - (a - 0.3) ** 2 - 2 * (b + 0.1) ** 2 + 0.01 * a * b}"
            )
    path = tmp_path / "ccd.csv"
    path.write_text("\n".join(lines) + "\n")
    code, out, err = run(["doe", "analyze", str(path), "--response", "y", "--json"])
    assert code == 0, err
    data = json.loads(out)
    assert {"stationary_point", "eigenvalues", "eigenvectors", "nature", "steepest_ascent"} <= set(
        data
    )
    assert set(data["stationary_point"]) >= {"coded", "natural"} and data["nature"] == "maximum"
    assert data["units"]["factors"]["a"] == "m/min"
    code, out, _ = run(
        ["doe", "analyze", str(path), "--response", "y", "--descent", "--distances", "0,1"]
    )
    assert code == 0 and "path of steepest descent" in out and "a [m/min]" in out
    code, _, err = run(["doe", "analyze", str(path), "--response", "y", "--distances", "0,x"])
    assert code == 1 and "--distances '0,x' must be comma-separated numbers" in err


def test_fit_options_block_text_factor_reduce_lenth(run, tmp_path: Path) -> None:
    rows = ["day,tool,v,T"]
    for day, shift in (("mon", 0.0), ("tue", 0.8)):
        for tool, lift in (("A", 0.0), ("B", 1.5)):
            for v, t in ((10, 8.0), (38, 5.0), (24, 6.6), (24, 6.4)):
                rows.append(f"{day},{tool},{v},{t + shift + lift}")
    path = tmp_path / "blocked.csv"
    path.write_text("\n".join(rows) + "\n")
    base = [
        "doe",
        "fit",
        str(path),
        "--factor",
        "v[m/min]=10:38",
        "--factor",
        "tool=A,B",
        "--response",
        "T[min]",
    ]
    code, out, err = run([*base, "--block", "day", "--model", "linear", "--json"])
    assert code == 0, err
    data = json.loads(out)
    terms = [t["term"] for t in data["terms"]]
    assert terms == ["Intercept", "day[tue]", "v", "tool[B]"] and data["block"] == "day"
    assert data["units"]["factors"]["v"] == "m/min" and data["units"]["response"] == "min"
    code, out, _ = run([*base, "--block", "day", "--model", "linear", "--coding", "sum", "--json"])
    assert code == 0 and json.loads(out)["coding"] == "sum"
    code, out, _ = run(
        [
            *base,
            "--block",
            "day",
            "--model",
            "linear",
            "--reduce",
            "0.05",
            "--reduce-error",
            "residual",
            "--reduce-method",
            "one-step",
            "--lenth",
            "sme",
        ]
    )
    assert code == 0 and "one-step, each term's p against the residual" in out
    code, _, err = run([*base, "--block", "tool"])
    assert code == 1 and "'tool' is given both as a factor and as the block" in err
    code, _, err = run([*base, "--coding", "helmert"])
    assert code == 1 and "coding" in err and "helmert" in err


def test_european_csv_and_overrides_through_the_command_line(
    run, table3: Path, tmp_path: Path
) -> None:
    eu = tmp_path / "eu.csv"
    lines = table3.read_text().splitlines()
    eu.write_text("\n".join(";".join(line.split(",")).replace(".", ",") for line in lines) + "\n")
    plain = run(["doe", "fit", str(table3), *FACTORS, "--response", "T", "--json"])
    euro = run(["doe", "fit", str(eu), *FACTORS, "--response", "T", "--json"])
    assert plain[0] == euro[0] == 0
    first, second = json.loads(plain[1]), json.loads(euro[1])
    assert first["coded"] == second["coded"] and first["anova"] == second["anova"]
    assert second["data"]["read_as"] == "semicolon-separated CSV with decimal commas"
    code, _, err = run(["doe", "fit", str(eu), *FACTORS, "--response", "T", "--decimal", "."])
    assert code == 1 and "a decimal comma, but the decimal mark was set to '.'" in err
    code, _, err = run(["doe", "fit", str(eu), *FACTORS, "--response", "T", "--sep", ","])
    assert code == 1 and "the header looks ';'-separated" in err


def test_fit_infers_factors_and_says_so(run, table3: Path) -> None:
    code, out, err = run(
        ["doe", "fit", str(table3), "--response", "T", "--model", "v,f,alpha,r,v:f"]
    )
    assert code == 0, err
    assert (
        "factors inferred from the data" in out
        and "not taken as factors: trial (bookkeeping)" in out
    )
    code, out, _ = run(
        [
            "doe",
            "fit",
            str(table3),
            "--factor",
            "v",
            "--factor",
            "f",
            "--response",
            "T",
            "--model",
            "linear",
        ]
    )
    assert (
        code == 0 and "taken from the data: v 10..38 (its minimum and maximum); f 0.04..0.22" in out
    )


def test_design_units_round_trip_into_fit(run, tmp_path: Path) -> None:
    runs = tmp_path / "runs.csv"
    code, _, err = run(
        [
            "doe",
            "design",
            "--factor",
            "v[m/min]=10:38",
            "--factor",
            "f[mm/rev]=0.04:0.22",
            "--center",
            "3",
            "-o",
            str(runs),
        ]
    )
    assert code == 0, err
    assert runs.read_text().splitlines()[0] == "run,v [m/min],f [mm/rev],point_type"
    code, out, _ = run(
        ["doe", "design", "--factor", "v[m/min]=10:38", "--factor", "f=0:1", "--json"]
    )
    assert json.loads(out)["units"]["factors"] == {"v": "m/min", "f": ""}
    lines = runs.read_text().splitlines()
    runs.write_text(
        "\n".join(
            [lines[0] + ",T [min]"]
            + [f"{l},{6 + i % 3 + 0.1 * i}" for i, l in enumerate(lines[1:])]
        )
        + "\n"
    )
    code, out, err = run(
        ["doe", "fit", str(runs), "--response", "T", "--model", "linear", "--json"]
    )
    assert code == 0, err
    data = json.loads(out)
    assert (
        data["units"]["factors"] == {"v": "m/min", "f": "mm/rev"}
        and data["units"]["response"] == "min"
    )
    code, _, err = run(
        ["doe", "fit", str(runs), "--factor", "v[m/s]", "--factor", "f", "--response", "T"]
    )
    assert code == 1 and "v is in m/min according to the data's header but m/s is given" in err


@pytest.mark.slow  # the reproduction takes several seconds
def test_reproduce_markdown_is_a_flag_as_for_edge(run) -> None:
    code, out, err = run(["doe", "reproduce", "--markdown"])  # exited 2 before (issue 11)
    assert code == 0, err
    assert out.startswith("#### ") and "|---|" in out


def test_reproduction_text_says_where_the_markdown_went() -> None:
    from honed.doe.paper import PaperReproduction
    from honed.workflows.doe import DoeReproduction

    tables = PaperReproduction(tables={"Table 5": [{"response": "T", "paper": 1.6, "ours": 1.63}]})
    written = DoeReproduction(reproduction=tables, markdown="r.md")
    assert written.summary().endswith("Markdown written to r.md")
    flag = DoeReproduction(reproduction=tables, markdown="r.md", as_markdown=True)
    assert flag.summary() == tables.to_markdown()
    assert flag.summary().startswith("#### Table 5")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--factor", "v=10:"], "must look like NAME=LOW:HIGH"),
        (["--factor", "tool=A"], "or NAME=A,B (two or more text levels)"),
        (["--factor", "tool=A,A"], "repeats a level"),
        (["--factor", "v[m/min=10:38"], "must look like NAME=LOW:HIGH"),
        (["--factor", "v10:38"], "or NAME alone (range from the data)"),
        (["--response", "T[min"], "--response 'T[min' must be a name with an optional [unit]"),
        (["--lenth", "both"], "--lenth 'both' is not supported"),
        (
            ["--reduce", "0.05", "--reduce-error", "lack-of-fit"],
            "--reduce-error 'lack_of_fit' is not supported",
        ),
        (["--sep", "|"], "separator '|' is not supported"),
        (["--sheet", "Runs"], "is a CSV file, which has no sheets"),
    ],
)
def test_fit_option_errors(run, table3: Path, args: list[str], message: str) -> None:
    base = ["doe", "fit", str(table3), "--response", "T"]
    code, out, err = run([*base, *args])
    assert code == 1 and err.startswith("error: ") and err.count("\n") == 1, err
    assert message in err


def test_every_doe_help_line_is_a_whole_sentence(run) -> None:
    import typer

    from honed.cli.doe import app

    group = typer.main.get_command(app)
    code, out, _ = run(["doe", "--help"])
    commands = out.split("Commands:")[1]
    assert code == 0 and "..." not in commands  # no cut-off command descriptions
    for name, command in group.commands.items():  # type: ignore[attr-defined]
        texts = [command.short_help, (command.help or "").strip()]
        texts += [p.help for p in command.params if getattr(p, "help", None)]
        for text in texts:
            assert text and text[0].isupper() and text.rstrip().endswith("."), (name, text)
        code, out, _ = run(["doe", name, "--help"])
        assert code == 0


def test_fit_predict_option_of_design_md(run, table3: Path) -> None:
    # DESIGN.md "Contract additions": honed doe fit ... --response Y [--predict ...]
    args = ["doe", "fit", str(table3), *FACTORS, "--response", "T", "--model", "v,f,alpha,r,v:f"]
    code, out, err = run([*args, "--predict", POINT, "--json"])
    assert code == 0, err
    fitted = json.loads(out)["predictions"][0]
    code, out, _ = run(
        [
            "doe",
            "predict",
            str(table3),
            *FACTORS,
            "--response",
            "T",
            "--model",
            "v,f,alpha,r,v:f",
            "--at",
            POINT,
            "--json",
        ]
    )
    assert json.loads(out)["points"][0] == fitted

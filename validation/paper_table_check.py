#!/usr/bin/env python3
"""ctest validation_paper_table: paper_table.py end to end on two tiny ensembles.

    /usr/bin/python3 validation/paper_table_check.py BUILD_DIR

Makes the development ensembles (`paper_table.py run --dev`: the quick pile, models A and
B, 2 seeds each, Verlet), reports them labelled verlet (so the arkode rows and the whole
eta 0.5 case have no ensemble), and checks, against the list of cells written out here
(not the script's own list): every cell has its row for both integrators; every verdict is
one of the allowed kinds; the cells without an ensemble say so; at least one tau cell of
each model was fitted (a number in "ours: value" and a statistical interval); Theta_aval is
measured; the provenance names the members' grainpile version and git revision and the
integrator; the CSV has the same rows; the five figures exist.
"""
import csv
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
EXPECTED = {
    "A0.95": ["tau at 14 deg (Fig. 1b)", "tau at Theta_aval - 1 (Eq. 4)", "tau at Theta_aval, t < t_aval (Eq. 4)",
              "tau at Theta_aval, t > t_aval (Eq. 5)", "Theta_aval [deg]", "t_W [s] (W minimum at Theta_aval)",
              "t_aval [s] (commencement)", "t_aval >= t_W", "surface grains moving at 14 deg (s >= 0.1 sigma)"],
    "A0.5": ["tau at Theta_aval, t < t_aval", "tau immediately after the commencement", "Theta_aval [deg]"],
    "B": ["tau at 17 deg (Fig. 3a)", "tau at Theta_aval - 1", "tau at Theta_aval, t < t_aval",
          "tau at Theta_aval, t about t_aval (Fig. 3b)", "Theta_aval [deg]", "t_aval [s] (commencement)"],
}
CASE_NAMES = {"A0.95": "model A, eta 0.95", "A0.5": "model A, eta 0.5", "B": "model B, e 0.75"}
VERDICTS = ("consistent", "differs", "not measurable, because ", "no paper value")

failures = []


def check(ok, what):
    print(("PASS " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def main():
    build = Path(sys.argv[1])
    script = [sys.executable, str(HERE / "paper_table.py")]
    with tempfile.TemporaryDirectory(prefix="paper_table_") as tmp:
        tmp = Path(tmp)
        subprocess.run(script + ["run", "--build", str(build), "--dev", str(tmp / "dev"), "--seeds", "2"], check=True)
        out = tmp / "out"
        proc = subprocess.run(script + ["report", "--build", str(build), "--out", str(out),
                                        "--ensemble", f"A0.95:verlet={tmp / 'dev' / 'A0.95'}",
                                        "--ensemble", f"B:verlet={tmp / 'dev' / 'B'}"],
                              capture_output=True, text=True)
        print(proc.stdout[-4000:], proc.stderr[-2000:])
        check(proc.returncode == 0, "report exits 0")
        md = (out / "paper_table.md").read_text() if (out / "paper_table.md").is_file() else ""
        check(md != "" and md.strip() in proc.stdout, "the table is printed as written")
        lines = [l for l in md.splitlines() if l.startswith("| ")]
        header = [c.strip() for c in lines[0].strip("|").split("|")] if lines else []
        rows = [dict(zip(header, [c.strip() for c in l.strip("|").split("|")])) for l in lines[1:]]
        for case, cells in EXPECTED.items():
            for integrator in ("verlet", "arkode"):
                for cell in cells:
                    match = [r for r in rows if r.get("cell") == cell and r.get("case") == CASE_NAMES[case]
                             and r.get("integrator") == integrator]
                    check(len(match) == 1, f"one row for {case} / {integrator} / {cell}")
                    if not match:
                        continue
                    verdict = match[0].get("verdict", "")
                    check(verdict.startswith(VERDICTS), f"{case} / {integrator} / {cell}: verdict {verdict!r}")
                    if integrator == "arkode" or case == "A0.5":
                        check(verdict.startswith("not measurable, because no "),
                              f"{case} / {integrator} / {cell}: without an ensemble says so")
        check(len(rows) == 2 * sum(len(c) for c in EXPECTED.values()), f"{len(rows)} rows, no others")
        for case, prefix in (("A0.95", "tau"), ("B", "tau")):
            fitted = [r for r in rows if r.get("case") == CASE_NAMES[case] and r.get("integrator") == "verlet"
                      and r["cell"].startswith(prefix) and re.match(r"^\d", r.get("ours: value", ""))
                      and r.get("statistical 95 % interval", "").startswith("[")]
            check(len(fitted) >= 1, f"{case}: at least one tau cell fitted ({len(fitted)})")
        theta = [r for r in rows if r["cell"] == "Theta_aval [deg]" and r.get("integrator") == "verlet"
                 and r.get("case") != CASE_NAMES["A0.5"]]
        check(all(re.match(r"^\d", r.get("ours: value", "")) for r in theta) and len(theta) == 2,
              "Theta_aval measured for both models")
        member = next((tmp / "dev" / "A0.95" / "members").glob("*/seed-1/summary.json"))
        summary = json.loads(member.read_text())
        stamp = f"grainpile {summary['grainpile_version']} ({summary['git_revision']})"
        check(stamp in md, f"provenance names {stamp}")
        check("verlet" in summary["integrator"] and summary["integrator"] in md, "provenance names the integrator")
        with open(out / "paper_table.csv") as f:
            csv_rows = list(csv.DictReader(f))
        check([r["cell"] for r in csv_rows] == [r["cell"] for r in rows], "the CSV has the table's rows")
        for name in ("fig1a.png", "fig1b.png", "fig1c.png", "fig3a.png", "fig3b.png"):
            check((out / name).is_file() and (out / name).stat().st_size > 1000, f"figure {name}")
        # The table goes into validation/README.md between its markers (here into a copy).
        sys.path.insert(0, str(HERE))
        import paper_table
        readme = tmp / "README.md"
        readme.write_text(f"intro\n{paper_table.BEGIN}\nold table\n{paper_table.END}\nafter\n")
        paper_table.README = readme
        paper_table.splice_readme(["Ensembles:", "", "| a | b |"])
        check(readme.read_text() == f"intro\n{paper_table.BEGIN}\nEnsembles:\n\n| a | b |\n{paper_table.END}\nafter\n",
              "the table replaces the text between the README's markers, nothing else")
        real = (HERE / "README.md").read_text()
        check(paper_table.BEGIN in real and paper_table.END in real, "validation/README.md has the markers")
    if failures:
        print(f"{len(failures)} checks failed")
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()

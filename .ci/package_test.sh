#!/usr/bin/env bash
# `make package-test`: the wheel, installed into a fresh venv outside the checkout, runs.
#
# Builds the wheel (in the fresh venv, with the locked setuptools and wheel), checks that it holds
# every module of experiments/ (as nlgpc_experiments), every config and the style file,
# installs it with the locked dependencies (--no-deps, hashes checked) into a temporary
# venv, and from a temporary folder runs `nlgpc-run experiment=fig3`,
# `python -m nlgpc_experiments.run plant=model2`, a two-job sweep (run twice: the second
# launches nothing) and the other entry points; `nlgpc-report` from an empty folder (one line
# naming the installed commands); checks their outputs, and that nothing was written into
# site-packages. Removes its temporary folders, also on failure.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PYTHON=${PYTHON:-python3}         # the interpreter of the fresh venv
LOCK=${LOCK:-$ROOT/requirements.lock}
UV=${UV:-$(command -v uv || true)}
TMP=$(mktemp -d "${TMPDIR:-/tmp}/nlgpc-package.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
step() { printf '\n== %s (%s)\n' "$*" "$(date -u +%T)"; }
fail() { echo "package-test: FAILED: $*" >&2; exit 1; }
t0=$SECONDS

step "a fresh venv with the locked dependencies (hashes checked; uv if there, else pip)"
"$PYTHON" -m venv "$TMP/venv"
VPY=$TMP/venv/bin/python
if [ -n "$UV" ] && [ -x "$UV" ]; then
    "$UV" pip install --quiet --python "$VPY" --compile-bytecode --require-hashes --no-deps -r "$LOCK"
else
    "$VPY" -m pip install --quiet --require-hashes --no-deps -r "$LOCK"
fi

step "build the wheel from a copy of the sources (a build in place leaves build/ behind)"
mkdir "$TMP/src"
tar -C "$ROOT" --exclude=__pycache__ -cf - pyproject.toml setup.py README.md \
    nlgpc experiments configs hydra_plugins | tar -C "$TMP/src" -xf -
"$VPY" -m pip wheel --quiet --no-deps --no-build-isolation --wheel-dir "$TMP/dist" "$TMP/src"
WHEEL=$(ls "$TMP"/dist/nlgpc-*.whl)
echo "$(basename "$WHEEL")"

step "the wheel holds every module, config and data file of the checkout"
"$VPY" - "$WHEEL" "$ROOT" <<'EOF'
import sys, zipfile
from pathlib import Path
names = set(zipfile.ZipFile(sys.argv[1]).namelist())
root = Path(sys.argv[2])
want = {"nlgpc_experiments/" + p.relative_to(root / "experiments").as_posix()
        for p in (root / "experiments").rglob("*") if p.suffix in {".py", ".mplstyle"}}
want |= {"nlgpc_experiments/configs/" + p.relative_to(root / "configs").as_posix()
         for p in (root / "configs").rglob("*.yaml")}
want |= {p.relative_to(root).as_posix() for p in (root / "nlgpc").rglob("*.py")}
want |= {p.relative_to(root).as_posix() for p in (root / "hydra_plugins").rglob("*.py")}
missing = sorted(want - names)
stray = sorted(n for n in names if n.split("/")[0] in {"experiments", "configs", "tests"})
if missing or stray:
    sys.exit(f"wheel: missing {missing[:10]} ({len(missing)}), stray {stray[:10]}")
print(f"{len(want)} files of the checkout all in the wheel; no top-level experiments/")
EOF

step "install the wheel"
"$VPY" -m pip install --quiet --no-deps "$WHEEL"
SITE=$("$VPY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
find "$SITE" -maxdepth 1 | sort > "$TMP/site-before"

mkdir "$TMP/work"
cd "$TMP/work"
unset PYTHONPATH
step "every module imports under its installed name; no top-level experiments"
"$VPY" - <<'EOF'
import importlib, importlib.util, pkgutil
import nlgpc_experiments
from nlgpc_experiments.paper.style import STYLE
from nlgpc_experiments.app.io import CONFIGS, ROOT
from pathlib import Path
walk = pkgutil.walk_packages(nlgpc_experiments.__path__, "nlgpc_experiments.")
mods = [m.name for m in walk if not m.name.endswith(".__main__")]
for m in mods:
    importlib.import_module(m)
assert importlib.util.find_spec("experiments") is None, "a top-level experiments is importable"
assert STYLE.is_file(), STYLE
assert (CONFIGS / "config.yaml").is_file() and "site-packages" in str(CONFIGS), CONFIGS
assert ROOT == Path.cwd(), (ROOT, Path.cwd())
print(f"{len(mods)} modules import; configs {CONFIGS}; outputs below {ROOT}")
EOF

step "from an empty folder: nlgpc-report says what to run, by the installed names"
mkdir "$TMP/empty"
( cd "$TMP/empty" && "$TMP/venv/bin/nlgpc-report" ) > "$TMP/empty.out" 2> "$TMP/empty.err" \
    && fail "nlgpc-report built a report from an empty folder"
[ "$(wc -l < "$TMP/empty.err")" -eq 1 ] || fail "not one line: $(cat "$TMP/empty.err")"
grep -q "python -m nlgpc_experiments.paper.reproduce" "$TMP/empty.err" \
    && grep -q "nlgpc-report --results DIR" "$TMP/empty.err" \
    || fail "the empty folder's message names no installed command: $(cat "$TMP/empty.err")"
grep -qE "make |experiments/" "$TMP/empty.err" && fail "it names the checkout: $(cat "$TMP/empty.err")"
[ -z "$(ls -A "$TMP/empty")" ] || fail "nlgpc-report wrote into the empty folder"
cat "$TMP/empty.err"

step "nlgpc-run --help, nlgpc-run experiment=fig3"
"$TMP/venv/bin/nlgpc-run" --help > help.txt
grep -q "experiment" help.txt || fail "nlgpc-run --help lists no experiment group"
"$TMP/venv/bin/nlgpc-run" experiment=fig3
ls outputs/fig3/*/metrics.csv outputs/fig3/*/trajectory.csv outputs/fig3/*/config.yaml
"$VPY" - "$ROOT/results/metrics.csv" <<'EOF'
import glob, sys
import pandas as pd
ref = pd.read_csv(sys.argv[1]).set_index("name").loc["fig3"]
(path,) = glob.glob("outputs/fig3/*/metrics.csv")
got = pd.read_csv(path).iloc[0]
assert abs(got["iae"] - ref["iae"]) <= 1e-6 * abs(ref["iae"]) + 1e-9, (got["iae"], ref["iae"])
print(f"installed fig3: IAE {got['iae']:.10g}, the committed results/metrics.csv {ref['iae']:.10g}")
EOF

step "python -m nlgpc_experiments.run plant=model2"
"$VPY" -m nlgpc_experiments.run plant=model2
ls outputs/*/*/metrics.csv | grep -qv fig3 || fail "no metrics.csv of the plant=model2 run"

step "a two-job sweep (-m seed=0,1), then the same again: nothing launched"
"$TMP/venv/bin/nlgpc-run" -m seed=0,1 hydra.sweep.dir=sweep
"$VPY" - <<'EOF'
import pandas as pd
from pathlib import Path
s = pd.read_csv("sweep/summary.csv")
assert sorted(s["seed"]) == [0, 1], s["seed"]
assert not s["status"].isin(["incomplete", "failed", "error"]).any(), s["status"]
for job in ("0", "1"):
    assert (Path("sweep") / job / ".complete.json").is_file(), job
print(f"summary.csv: {len(s)} rows, status {sorted(set(s['status']))}; both jobs complete")
EOF
"$TMP/venv/bin/nlgpc-run" -m seed=0,1 hydra.sweep.dir=sweep | tee again.txt
grep -q "resume: 2 of 2 jobs complete, not launched; launching 0" again.txt \
    || fail "the complete sweep was launched again"

step "a user's plant: the example's config folder (pkg://) and a module of one's own"
"$VPY" -m nlgpc_experiments.run "hydra.searchpath=[pkg://nlgpc_experiments.examples.configs]" \
    plant=vandevusse samples=80 hydra.run.dir=vdv
grep -q "status" vdv/metrics.csv || fail "no metrics.csv of the van de Vusse run"
mkdir -p myconf/plant
printf '%s\n' "class Tank:" "    envelope = (0.0, 10.0)" "    y_rest, u_rest = 4.0, 1.0" \
    "    def reset(self, rng):" "        self.h = 4.0" "        return self.h" \
    "    def step(self, u):" "        self.h = max(self.h + 0.2 * (u - 0.5 * self.h**0.5), 0.0)" \
    "        return self.h" > myplants.py
printf '%s\n' "defaults: [user_schema, _self_]" "name: tank" "_target_: myplants.Tank" \
    "u_bounds: [0, 3]" "setpoints: [5, 3]" "model_nB: [0]" > myconf/plant/tank.yaml
PYTHONPATH=. "$VPY" -m nlgpc_experiments.run "hydra.searchpath=[file://$PWD/myconf]" plant=tank \
    samples=80 hydra.run.dir=tank
grep -q "tank" tank/metrics.csv || fail "no metrics.csv of the user's tank run"

step "the other entry points"
"$VPY" -m nlgpc_experiments.app.collect sweep --out collected.csv
test -s collected.csv
"$VPY" -m nlgpc_experiments.report --help > /dev/null
"$VPY" -m nlgpc_experiments.checks.compare --help > /dev/null
"$VPY" -m nlgpc_experiments.checks.regression --help > /dev/null
"$VPY" -m nlgpc_experiments.paper.figures --help > /dev/null

step "nothing written into site-packages; outputs below the working folder"
find "$SITE" -maxdepth 1 | sort | diff "$TMP/site-before" - || fail "site-packages changed"
find "$SITE" -name outputs -o -name multirun -o -name results | grep . && fail "outputs in site-packages"
ls -d outputs multirun 2>/dev/null || true
echo "package-test: OK in $((SECONDS - t0)) s"

"""The package: every module imports, the wheel ships everything, configs name the app.

The whole installed round trip (a fresh venv, the wheel, runs and a sweep from another
folder) is ``make package-test`` (``.ci/package_test.sh``), in CI after ``make test``.
"""

from __future__ import annotations

import importlib
import pkgutil
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pandas as pd
import pytest
from hydra.utils import get_class
from omegaconf import OmegaConf

import experiments
from experiments.app import io, resume, schemas

ROOT = Path(__file__).resolve().parents[2]


def test_every_module_of_experiments_imports() -> None:
    """Catches an import of a name a module no longer has (seen after a split)."""
    walk = pkgutil.walk_packages(experiments.__path__, "experiments.")
    names = [m.name for m in walk if not m.name.endswith(".__main__")]
    assert {"experiments.app.run", "experiments.report.build", "experiments.checks.compare"} <= set(
        names
    )
    for name in names:
        importlib.import_module(name)


def test_no_absolute_experiments_import_inside_the_package() -> None:
    """Installed as nlgpc_experiments, an ``import experiments…`` inside it would fail."""
    bad = []
    for path in (ROOT / "experiments").rglob("*.py"):
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            code = line.split("#")[0].strip()
            if code.startswith(("import experiments", "from experiments")):
                bad.append(f"{path.relative_to(ROOT)}:{n}: {code}")
    assert not bad, bad


def test_checkout_layout_reads_the_checkouts_configs() -> None:
    assert io.CONFIGS == ROOT / "configs"
    assert io.ROOT == ROOT
    assert (io.CONFIGS / "config.yaml").is_file()


def test_callback_targets_resolve_to_the_running_package() -> None:
    """``${nlgpc_app:}``: the callbacks load from ``experiments`` here (installed: ours)."""
    schemas.register()
    cfg = OmegaConf.load(ROOT / "configs" / "config.yaml")
    targets = [str(cb["_target_"]) for cb in cfg.hydra.callbacks.values()]
    assert targets == [
        "experiments.app.preflight.Preflight",
        "experiments.app.failures.ReportFailures",
        "experiments.app.callbacks.SweepCallback",
    ]
    for target in targets:
        get_class(target)


def test_the_sweeper_plugin_is_known_to_hydra() -> None:
    from hydra.core.plugins import Plugins

    resume.register_sweeper()
    cls = Plugins.instance().class_name_to_class[resume.SWEEPER]
    assert cls.__name__ == "ResumeSweeper"
    sweeper = OmegaConf.load(ROOT / "configs" / "hydra" / "sweeper" / "nlgpc_resume.yaml")
    assert sweeper["_target_"] == resume.SWEEPER


def test_runs_groups_consecutive_job_numbers() -> None:
    assert resume.runs([]) == []
    assert resume.runs([0, 1, 3, 4, 5, 8]) == [[0, 1], [3, 4, 5], [8]]
    assert resume.runs([7]) == [[7]]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel, built once for the tests that need it (one xdist group, so one worker),
    from a copy of the sources with the locked setuptools (no network)."""
    tmp_path = tmp_path_factory.mktemp("wheel")
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy(ROOT / name, src)
    for name in ("nlgpc", "experiments", "configs", "hydra_plugins"):
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__"))
    build = ["pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation"]
    out = subprocess.run(
        [sys.executable, "-m", *build, "--wheel-dir", str(tmp_path / "dist"), str(src)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    (wheel,) = (tmp_path / "dist").glob("nlgpc-*.whl")
    return wheel


@pytest.mark.xdist_group("wheel")
def test_the_wheel_ships_every_module_config_the_style_and_the_templates(wheel: Path) -> None:
    """Built from a copy of the sources with the locked setuptools (no network)."""
    names = set(zipfile.ZipFile(wheel).namelist())
    app = ROOT / "experiments"
    want = {
        "nlgpc_experiments/" + p.relative_to(app).as_posix()
        for p in app.rglob("*")
        if p.suffix in {".py", ".mplstyle", ".j2"}  # the report's templates too
    }
    want |= {
        "nlgpc_experiments/configs/" + p.relative_to(ROOT / "configs").as_posix()
        for p in (ROOT / "configs").rglob("*.yaml")
    }
    want.add("hydra_plugins/nlgpc_resume/resume_sweeper.py")
    want.add("nlgpc_experiments/examples/configs/plant/vandevusse.yaml")  # a user's folder
    assert sorted(want - names) == []
    for sub in ("app", "paper", "claims", "studies", "report", "checks"):
        assert f"nlgpc_experiments/{sub}/__init__.py" in names
    assert not [n for n in names if n.split("/")[0] in {"experiments", "configs", "tests"}]
    (entry,) = [n for n in names if n.endswith(".dist-info/entry_points.txt")]
    scripts = zipfile.ZipFile(wheel).read(entry).decode()
    assert "nlgpc-run = nlgpc_experiments.app.cli:main" in scripts
    assert "nlgpc-report = nlgpc_experiments.report.build:cli" in scripts


def test_the_report_from_an_empty_folder_names_the_installed_commands(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Installed (the package is ``nlgpc_experiments``), the report from an empty folder
    says what to run by the names the user has, never ``make`` or a checkout module."""
    from experiments.app.csvfile import BadFile
    from experiments.report import inputs

    monkeypatch.setattr(inputs, "PACKAGE", tmp_path / "site-packages" / "nlgpc_experiments")
    with pytest.raises(BadFile) as e:
        inputs.check_inputs(tmp_path / "results")
    line = str(e.value)
    assert len(line.splitlines()) == 1
    assert "`python -m nlgpc_experiments.paper.reproduce --no-figures`" in line
    assert "`nlgpc-report --results DIR`" in line
    assert "make " not in line and "experiments." not in line.replace("nlgpc_experiments.", "")
    assert not (tmp_path / "results").exists()


USER_MODULE = """
class Tank:
    envelope = (0.0, 10.0)
    y_rest, u_rest = 4.0, 1.0

    def reset(self, rng):
        self.h = 4.0
        return self.h

    def step(self, u):
        self.h = max(self.h + 0.2 * (u - 0.5 * self.h**0.5), 0.0)
        return self.h
"""


@pytest.mark.slow
@pytest.mark.xdist_group("wheel")
def test_the_installed_package_runs_a_users_plant_and_config_folder(
    tmp_path: Path, wheel: Path
) -> None:
    """Installed (the wheel into a folder of its own, run from another folder): the example's
    config folder by ``pkg://``, and a user's module and folder by ``plant._target_``."""
    site = tmp_path / "site"
    out = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target",
         str(site), str(wheel)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    work = tmp_path / "work"
    (work / "myconf" / "plant").mkdir(parents=True)
    (work / "myplants.py").write_text(USER_MODULE)
    (work / "myconf" / "plant" / "tank.yaml").write_text(
        "defaults:\n  - user_schema\n  - _self_\nname: tank\n_target_: myplants.Tank\n"
        "u_bounds: [0, 3]\nsetpoints: [5, 3]\nmodel_nB: [0]\n"
    )
    env = {**__import__("os").environ, "PYTHONPATH": f"{site}:{work}"}
    runs = {
        "vdv": ["hydra.searchpath=[pkg://nlgpc_experiments.examples.configs]", "plant=vandevusse"],
        "tank": [f"hydra.searchpath=[file://{work / 'myconf'}]", "plant=tank"],
    }
    for name, args in runs.items():
        cmd = [sys.executable, "-m", "nlgpc_experiments.run", *args, "samples=80",
               f"hydra.run.dir={work / name}"]  # fmt: skip
        done = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        row = pd.read_csv(work / name / "metrics.csv").iloc[0]
        assert row["plant"] == {"vdv": "vandevusse", "tank": "tank"}[name]
        assert "pole_radius" in pd.read_csv(work / name / "trajectory.csv").columns
    target = "_target_: nlgpc_experiments.examples.vandevusse.VanDeVussePlant"
    assert target in (work / "vdv" / "config.yaml").read_text()  # the installed app's name

"""results/provenance.json and requirements.lock: what produced the results, pinned."""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

import numpy as np
import pytest

from experiments.app import provenance as prov
from experiments.app.compose import compose_config
from experiments.app.run import run

ROOT = Path(__file__).resolve().parents[2]


def locked() -> dict[str, str]:
    pins = re.findall(
        r"^([A-Za-z0-9_.\-]+)==([^\s\\]+)", (ROOT / "requirements.lock").read_text(), re.M
    )
    return {prov._canonical(name): version for name, version in pins}


def test_record_is_stable_and_has_no_time_in_it() -> None:
    text = prov.render(prov.provenance())
    assert text == prov.render(prov.provenance())
    assert not re.search(r"\d{4}-\d{2}-\d{2}|\d{2}:\d{2}:\d{2}", text)
    assert json.loads(text)["environment"]["packages"]["numpy"] == np.__version__


def test_config_hash_is_the_hash_of_the_config_a_run_writes(tmp_path: Path) -> None:
    """The recorded hash is SHA-256 of the config.yaml that `experiments.run` saves."""
    runs = prov.paper_runs()
    run(compose_config(["experiment=fig1", "samples=20"]), tmp_path)
    assert runs["fig1"]["seeds"]["seed"] == 0
    written = hashlib.sha256((tmp_path / "config.yaml").read_bytes()).hexdigest()
    assert written != runs["fig1"]["config_sha256"]  # samples=20 is another config
    run(compose_config(["experiment=fig1"]), tmp_path)
    written = hashlib.sha256((tmp_path / "config.yaml").read_bytes()).hexdigest()
    assert written == runs["fig1"]["config_sha256"]


def test_runtime_packages_are_the_dependency_closure() -> None:
    pkgs = prov.runtime_packages()
    assert pkgs["hydra-core"] == "1.3.8"
    assert {"numpy", "omegaconf", "antlr4-python3-runtime", "submitit", "tqdm"} <= set(pkgs)
    assert "pytest" not in pkgs and "ruff" not in pkgs  # test extras are not run-time needs


def test_every_runtime_package_is_pinned_in_the_lock_and_installed_at_that_version() -> None:
    pins = locked()
    for name, version in prov.runtime_packages().items():
        assert pins.get(name) == version, f"{name}: installed {version}, locked {pins.get(name)}"
    for name in ("pytest", "hypothesis", "ruff", "setuptools", "wheel"):
        assert name in pins


def test_committed_record_matches_the_configs_and_sweeps() -> None:
    if not prov.PROVENANCE.is_file():
        pytest.skip("no results/provenance.json yet: `make results` writes it")
    committed = json.loads(prov.PROVENANCE.read_text())
    assert committed["paper_runs"] == prov.paper_runs()
    assert committed["claim_sweeps"] == prov.sweep_seeds()
    assert committed["environment"]["packages"] == {
        k: locked()[k] for k in committed["environment"]["packages"]
    }


def test_seed_keys_finds_every_seed() -> None:
    cfg = {"seed": 3, "controller": {"order_seed": 1, "lam": 0.1}, "n_seeds": 5, "plant": None}
    assert prov.seed_keys(cfg) == {"seed": 3, "controller.order_seed": 1, "n_seeds": 5}
    assert prov.paper_runs()["fig2"]["seeds"] == {
        "seed": 0,
        "controller.order_seed": 0,
        "n_seeds": 1,
    }


def test_ranges_and_differences() -> None:
    assert prov._ranges([0, 1, 2, 5, 7, 8, 10, 11, 12]) == "0-2,5,7-8,10-12"
    assert prov._ranges([]) == ""
    assert prov.differences({"a": {"b": 1, "c": 2}}, {"a": {"b": 1, "c": 3}, "d": 0}) == [
        "a.c: 2 -> 3",
        "d: None -> 0",
    ]

"""Datasets from Python: furrow.generate_dataset and furrow.check_dataset give what `furrow dataset`
and `furrow check` give, byte for byte (docs/python.md, docs/dataset.md)."""
import json
import pathlib

import pytest

import furrow

from conftest import data_path, run_cli


def tree(folder):
    """{relative path: bytes} of every file under `folder`."""
    root = pathlib.Path(folder)
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def config(tmp_path_factory):
    base = tmp_path_factory.mktemp("dataset")
    model = data_path("ict-facekit/FaceXModel")
    r = run_cli("make-fixture-identity", "--mesh", model / "generic_neutral_mesh.obj", "--materials", "M_Face",
                "--size", "64", "--seed", "5", "-o", base / "id5")
    assert r.returncode == 0, r.stderr
    c = {"furrow_dataset": 1, "seed": 4, "count": 3, "samples_per_identity": 1, "identities": ["id5"],
         "model": str(model), "expression": {"shapes": ["jawOpen", "eyeBlink_L"]},
         "wrinkles": {"subdivision": 0},
         "image": {"size": 32, "spp": 4, "min_spp": 2, "bounces": 1}}
    (base / "cfg.json").write_text(json.dumps(c))
    return base, c


def test_generate_dataset_gives_the_clis_bytes(config):
    base, c = config
    seen = []
    r = furrow.generate_dataset(c, base / "py", progress=seen.append, base=base)
    assert r["rendered"] == 3 and r["skipped"] == 0 and r["manifest_written"]
    assert [p["done"] for p in seen][-3:] == [1, 2, 3] and all(p["total"] == 3 for p in seen)
    cli = run_cli("dataset", "--config", base / "cfg.json", "--out", base / "cli", "--quiet")
    assert cli.returncode == 0, cli.stderr
    assert tree(base / "py") == tree(base / "cli")
    # a rerun resumes: nothing left to render
    again = furrow.generate_dataset(str(base / "cfg.json"), base / "py")
    assert again["rendered"] == 0 and again["skipped"] == 3
    check = furrow.check_dataset(base / "py")
    assert check["ok"] and check["complete"] == 3, check["problems"]


def test_generate_dataset_refuses_a_bad_config_naming_the_key(config):
    base, c = config
    bad = dict(c, image={"size": 8})
    with pytest.raises(ValueError, match="image.size"):
        furrow.generate_dataset(bad, base / "bad", base=base)
    assert not (base / "bad").exists()

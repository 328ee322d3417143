"""Study.load / from_dict: the CLI's schema and errors; info() and bench() as dicts."""
import json

import numpy as np
import pytest

from conftest import ROOT, run_cli


def test_errors_carry_the_cli_message(tvcast, tmp_path):
    bad = {"name": "bad", "modalities": [{"name": "x", "kind": "SPECT", "source": {"phantom": "fireball", "size": 1}}]}
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    cli = run_cli("render", tmp_path / "bad.json", "--out", tmp_path / "out", check=False)
    assert cli.returncode == 1
    with pytest.raises(ValueError) as e:
        tvcast.Study.load(tmp_path / "bad.json").render()
    assert cli.stderr.strip() == f"tvcast: error: {e.value}"
    assert "/modalities/0/source/size" in str(e.value)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("d,match", [
    ({"modalities": []}, "modalities"),
    ({"name": "x", "modalities": [{"kind": "SPECT", "source": {"array": "nope"}}]}, "no array named 'nope'"),
    ({"name": "x", "modalities": [{"kind": "SPECT", "source": {"phantom": "fireball"}}], "render": {"step_mm": -1}},
     "/render/step_mm"),
    ({"name": "x", "modalities": [{"kind": "SPECT", "source": {"phantom": "fireball"}}], "nonsense": 1}, "nonsense"),
])
def test_bad_dicts_raise_value_error_naming_the_field(tvcast, d, match):
    with pytest.raises(ValueError, match=match):
        tvcast.Study.from_dict(d).render(size=(8, 8), frames=0)


def test_a_dict_is_the_study_file_it_would_be(tvcast, tmp_path):
    d = json.loads((ROOT / "studies" / "fireball.json").read_text())
    a = tvcast.Study.from_dict(d).render(size=(40, 40), frames=range(0, 2))
    b = tvcast.Study.load(ROOT / "studies" / "fireball.json").render(size=(40, 40), frames=range(0, 2))
    assert np.array_equal(a, b)


def test_info_gives_the_cli_table_1_figures(tvcast):
    path = ROOT / "studies" / "fireball.json"
    info = tvcast.Study.load(path).info()
    m = info["modalities"][0]
    assert info["name"] == "fireball" and m["frames"] == 10 and m["dims"] == [100, 100, 100]
    text = run_cli("info", path).stdout
    assert f"r_occ {m['trl']['r_occ']:.2f}" in text and f"codes {m['trl']['codes']}" in text


def test_bench_returns_the_bench_record(tvcast):
    r = tvcast.Study.load(ROOT / "studies" / "fireball.json").bench(methods=["bf-sl1", "coh-sl3"], size=(48, 48))
    names = [m["method"] for m in r["methods"]]
    assert names == ["bf-sl1", "coh-sl3"]
    assert all(m["identical_to_bf_sl1"] for m in r["methods"])
    with pytest.raises(ValueError, match="methods"):
        tvcast.Study.load(ROOT / "studies" / "fireball.json").bench(methods=["fast"])

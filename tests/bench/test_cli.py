"""``marstta bench`` checks its settings before it runs anything."""

import pytest

from marstta.cli import main


@pytest.mark.parametrize("extra, message", [
    (["--classifier", "learned"], "needs perception='navcam'"),
    (["--env", "bogus=1"], "unknown MarsTTAEnv arguments"),
    (["--env", 'rover={"max_speed_mps": -1}'], "max_speed_mps"),
    (["--env", 'rover={"top_speed": 1}'], "unknown rover fields"),
])
def test_bench_rejects_bad_env_settings_before_running(tmp_path, capsys, extra, message):
    out = tmp_path / "results"
    args = ["bench", "--agents", "straight", "--seeds", "0", "--out", str(out), *extra]
    assert main(args) == 2
    assert message in capsys.readouterr().out
    assert not out.exists()

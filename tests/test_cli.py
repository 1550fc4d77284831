"""The command line: the curve figures, and errors for unknown commands."""

import subprocess
import sys

from symmuscle.__main__ import main
from symmuscle.plots import FIGURES


def test_curves_command_writes_every_figure(tmp_path, capsys):
    assert main(["curves", "--out", str(tmp_path)]) == 0
    for name in FIGURES:
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    assert capsys.readouterr().out.count("wrote") == len(FIGURES)


def test_figure_shows_the_curve_it_names(tmp_path):
    import matplotlib.image as mpimg

    path = FIGURES["figure_4_9_millard_force_length.png"](str(tmp_path / "f.png"))
    image = mpimg.imread(path)
    red = (image[..., 0] > 0.8) & (image[..., 1] < 0.2) & (image[..., 2] < 0.2)
    green = (image[..., 1] > 0.4) & (image[..., 0] < 0.2) & (image[..., 2] < 0.2)
    assert red.sum() > 500 and green.sum() > 500


def test_unknown_command_fails():
    result = subprocess.run([sys.executable, "-m", "symmuscle", "nonsense"],
                            capture_output=True, text=True)
    assert result.returncode != 0 and "invalid choice" in result.stderr

"""``--plot FILE`` of the sub-commands, read back as a user would open the file.

The reference of each file is the figure the result's own ``.plot()`` makes through the API
(the same result computed with ``brakectl.<function>``, not the CLI): a PNG has its size in
pixels, ``figsize * dpi`` at the dpi ``brakectl.plot.save`` writes (matplotlib.image.imread, to
within the rounding to whole pixels);
an SVG is XML whose ``width``/``height`` are the figure size in points (72 per inch, the SVG
and PDF unit); a PDF starts with ``%PDF`` and has exactly one page, of the figure's size
(its ``/MediaBox``). A suffix other than .png/.svg/.pdf is one line, exit 2, nothing written.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import brakectl
from brakectl.cli import main

ROOT = Path(__file__).resolve().parents[2]
MODEL = str(ROOT / "examples" / "my_brake.toml")
"""A 4-DOF model file with an [io] table (examples/README.md)."""
# A PNG is also compared pixel for pixel with the API result's figure saved the same way
# (brakectl.plot.style.save_plot), so that the file shows that result, not only its size.

PAPER = brakectl.preset("paper")
RPM = 2 * np.pi / 60


def _figure_size(result_plot) -> tuple[float, float]:
    """``(width_in, height_in)`` of the figure the result's ``.plot()`` makes."""
    import matplotlib.pyplot as plt

    drawn = result_plot()
    fig = (np.ravel(drawn)[0] if np.ndim(drawn) else drawn).get_figure(root=True)
    w, h = fig.get_size_inches()
    plt.close(fig)
    return float(w), float(h)


def _png_dpi(path: Path) -> tuple[float, float]:
    """The resolution a PNG file says it has (its pHYs chunk, read by Pillow), dots per inch."""
    from PIL import Image

    with Image.open(path) as img:
        return tuple(float(d) for d in img.info["dpi"])


def _save_dpi(tmp_path: Path) -> float:
    """The dpi of a PNG that ``brakectl.plot.save`` (the API's figures, 300 dpi by the README)
    writes, read back from the file: the reference resolution of the command line's PNGs."""
    import matplotlib.pyplot as plt

    from brakectl.plot import save

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    (png,) = save(fig, str(tmp_path / "api"))
    plt.close(fig)
    dpi = _png_dpi(Path(png))
    assert dpi[0] == pytest.approx(dpi[1], abs=0.01)
    return dpi[0]


DPI = 300
"""The README's resolution of the PNGs of ``brakectl.plot.save``."""


def _check_png(path: Path, result_plot, same_figure: bool = True) -> None:
    import matplotlib.image as mpimg

    w, h = _figure_size(result_plot)
    dpi = DPI
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    assert abs(img.shape[1] - w * dpi) < 1 and abs(img.shape[0] - h * dpi) < 1, (
        img.shape, (w * dpi, h * dpi))
    # something was drawn: more than a blank page (background plus a few colours)
    colours = np.unique(img.reshape(-1, img.shape[2]).round(3), axis=0)
    assert len(colours) > 20
    # and it is the API result's figure: the same result drawn by its .plot() and saved the
    # same way gives the same pixels (a figure of other data, e.g. poles at another speed,
    # differs)
    if not same_figure:
        return
    from brakectl.plot.style import save_plot

    reference = path.with_name("reference.png")
    save_plot(result_plot, reference, "png")
    assert np.array_equal(mpimg.imread(reference), img)


def _check_svg(path: Path, result_plot) -> None:
    w, h = _figure_size(result_plot)
    root = ET.parse(path).getroot()
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    width, height = (float(root.attrib[k].removesuffix("pt")) for k in ("width", "height"))
    assert width == pytest.approx(72 * w, abs=1e-3) and height == pytest.approx(72 * h, abs=1e-3)
    assert len(list(root.iter("{http://www.w3.org/2000/svg}path"))) > 10


def _check_pdf(path: Path, result_plot) -> None:
    w, h = _figure_size(result_plot)
    data = path.read_bytes()
    assert data.startswith(b"%PDF")
    assert len(re.findall(rb"/Type\s*/Page\b", data)) == 1  # /Pages (the tree) not counted
    box = re.search(rb"/MediaBox\s*\[\s*0\s+0\s+([\d.]+)\s+([\d.]+)\s*\]", data)
    assert box and float(box[1]) == pytest.approx(72 * w, abs=1e-3)
    assert float(box[2]) == pytest.approx(72 * h, abs=1e-3)


CHECK = {".png": _check_png, ".svg": _check_svg, ".pdf": _check_pdf}


def _run_plot(capsys, tmp_path, argv, suffix, result_plot):
    path = tmp_path / f"figure{suffix}"
    code = main([*argv, "--plot", str(path)])
    err = capsys.readouterr().err
    assert code == 0, err
    assert f"wrote {path}" in err
    CHECK[suffix](path, result_plot)


# each command with a small model and a short range; the API call that gives the same result
CASES = {
    "poles": (["poles", "--speed", "600rpm"],
              lambda: brakectl.pole_map(PAPER, [600 * RPM]).plot(), ".png"),
    "poles-modes": (["poles", "--model", MODEL, "--speed", "40", "--modes", "2"],
                    lambda: brakectl.pole_map(brakectl.load_model(MODEL), [40.0],
                                              modes=2).plot(), ".svg"),
    "critical-speed": (["critical-speed", "--range", "1:100"],
                       lambda: brakectl.critical_speeds(PAPER, (1, 100)).plot(), ".svg"),
    "boundary": (["boundary", "--vary", "k=1e6:1e7:3", "--range", "1:100"],
                 lambda: brakectl.stability_boundary(PAPER, "k", np.linspace(1e6, 1e7, 3),
                                                     (1, 100)).plot(), ".pdf"),
    "floquet": (["floquet", "--speed", "10"],
                lambda: brakectl.floquet(PAPER, 10.0).plot(), ".png"),
    "modes": (["modes", "--speed", "10"],
              lambda: brakectl.modal_table(PAPER, 10.0).plot(), ".png"),
    "modes-model": (["modes", "--model", MODEL, "--speed", "40"],
                    lambda: brakectl.modes(brakectl.load_model(MODEL), 40.0).plot(), ".pdf"),
    "simulate-model": (["simulate", "--model", MODEL, "--speed", "40", "--duration", "0.02",
                        "--x0", "q1=1e-6", "--out", "-"],
                       lambda: brakectl.time_response(brakectl.load_model(MODEL), 40.0, 0.02,
                                                      x0={"q1": 1e-6},
                                                      sample_rate=20000.0).plot(), ".png"),
    "simulate": (["simulate", "--speed", "10", "--duration", "0.005", "--out", "-"],
                 lambda: brakectl.simulate(PAPER, 10.0, 0.005, sample_rate=20000.0,
                                           max_step=5e-5).plot(), ".svg"),
    "critical-value": (["critical-value", "--vary", "mu=0:1", "--speed", "20"],
                       lambda: brakectl.critical_values(PAPER, "mu", (0, 1),
                                                        speed=20.0).plot(), ".pdf"),
    "mac": (["mac", "--speeds", "10,20"],
            lambda: brakectl.mac(brakectl.modes(PAPER, 10.0),
                                 brakectl.modes(PAPER, 20.0)).plot(), ".png"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_plot_file_has_the_size_of_the_results_figure(case, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv, result_plot, suffix = CASES[case]
    _run_plot(capsys, tmp_path, argv, suffix, result_plot)


@pytest.mark.parametrize("suffix", sorted(CHECK))
def test_every_format_of_one_command(suffix, capsys, tmp_path):
    _run_plot(capsys, tmp_path, ["critical-value", "--vary", "mu=0:1", "--speed", "20"],
              suffix, lambda: brakectl.critical_values(PAPER, "mu", (0, 1), speed=20.0).plot())


def test_boundary_of_several_angles_on_one_figure(capsys, tmp_path):
    # one file, one axes per figure: the two boundaries share it (each labelled in the legend)
    path = tmp_path / "b.png"
    code = main(["boundary", "--vary", "k=1e6:1e7:3", "--range", "1:100",
                 "--alpha", "30deg,45deg", "--plot", str(path)])
    assert code == 0, capsys.readouterr().err
    _check_png(path, lambda: brakectl.stability_boundary(PAPER, "k", np.linspace(1e6, 1e7, 3),
                                                         (1, 100)).plot(), same_figure=False)


def test_study_plot_is_the_propensity_figure(capsys, tmp_path, write_toml):
    from dask.distributed import Client, LocalCluster

    scatter = write_toml('[sampling]\nmethod = "sobol"\nn = 8\nseed = 5\n'
                         '[scatter.brake]\nmu = { dist = "uniform", low = 0.25, high = 0.45 }\n',
                         "scatter.toml")
    out, path = tmp_path / "s.nc", tmp_path / "propensity.svg"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=":0") as cluster, Client(cluster):
        code = main(["study", "--scatter", str(scatter), "--out", str(out), "--speeds",
                     "2:12:3", "--batch-size", "8", "--scheduler", cluster.scheduler_address,
                     "--plot", str(path)])
    assert code == 0, capsys.readouterr().err
    import xarray as xr

    with xr.open_dataset(out) as ds:
        prop = brakectl.propensity(ds.load())
    _check_svg(path, prop.plot)


COMMANDS = {
    "poles": ["poles", "--speed", "5"],
    "critical-speed": ["critical-speed", "--range", "1:100"],
    "boundary": ["boundary", "--vary", "k=1e6:1e7:3"],
    "study": ["study", "--scatter", "s.toml", "--out", "s.nc"],
    "floquet": ["floquet", "--speed", "10"],
    "modes": ["modes", "--speed", "10"],
    "simulate": ["simulate", "--speed", "10", "--duration", "0.01", "--out", "-"],
    "critical-value": ["critical-value", "--vary", "mu=0:1", "--speed", "20"],
    "chart": ["chart", "--x", "speed=1:100", "--y", "mu=0:1"],
    "mac": ["mac", "--speeds", "10,20"],
}


@pytest.mark.parametrize("name", ["figure.gif", "figure", "figure.png.txt", "figure.jpeg"])
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_other_suffix_is_one_line_and_exit_2(command, name, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = main([*COMMANDS[command], "--plot", name])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("brakectl: error: ")
    assert "--plot" in err and repr(name) in err and ".png, .svg or .pdf" in err
    assert list(tmp_path.iterdir()) == []


def test_an_unwritable_plot_file_fails_before_the_computation(capsys, tmp_path):
    path = tmp_path / "no such folder" / "f.png"
    code = main(["boundary", "--vary", "k=1e6:1e7:3", "--plot", str(path)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "cannot write --plot" in err


def test_the_command_lines_png_has_the_dpi_of_plot_save(capsys, tmp_path):
    # one resolution for every PNG: the API's brakectl.plot.save writes DPI (read back from
    # its file), and poles --plot writes figsize * that many pixels, saying that dpi
    assert _save_dpi(tmp_path) == pytest.approx(DPI, abs=0.01)
    path = tmp_path / "poles.png"
    assert main(["poles", "--speed", "5", "--plot", str(path)]) == 0, capsys.readouterr().err
    import matplotlib.image as mpimg

    w, h = _figure_size(lambda: brakectl.pole_map(PAPER, [5.0]).plot())
    height, width = mpimg.imread(path).shape[:2]
    assert abs(width - w * DPI) < 1 and abs(height - h * DPI) < 1, ((width, height), (w, h))
    assert _png_dpi(path) == pytest.approx((DPI, DPI), abs=0.01)


def test_the_suffix_may_be_upper_case(capsys, tmp_path):
    path = tmp_path / "POLES.PNG"
    assert main(["poles", "--speed", "5", "--plot", str(path)]) == 0, capsys.readouterr().err
    _check_png(path, lambda: brakectl.pole_map(PAPER, [5.0]).plot())


def test_drawn_on_agg_whatever_backend_the_user_set(tmp_path):
    # a backend matplotlib cannot load: pyplot itself fails with it (checked in the same
    # environment first), --plot draws on Agg all the same (no window, no display)
    import os
    import subprocess
    import sys

    env = dict(os.environ, MPLBACKEND="module://no_such_backend")
    plain = subprocess.run([sys.executable, "-c", "import matplotlib.pyplot as p; p.subplots()"],
                           env=env, capture_output=True, text=True)
    assert plain.returncode != 0 and "no_such_backend" in plain.stderr
    path = tmp_path / "poles.png"
    proc = subprocess.run([sys.executable, "-m", "brakectl.cli", "poles", "--speed", "5",
                           "--plot", str(path)], env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    _check_png(path, lambda: brakectl.pole_map(PAPER, [5.0]).plot())

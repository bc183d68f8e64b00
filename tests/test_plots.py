"""Every plot the CLI writes, rendered on small cases: no text is clipped by the figure's edge
(titles, axis and tick labels, legends, annotations), one-signed maps are sequential and
signed ones diverging about zero, the run-up's FFT axis ends near its content and the network
transient's event lines say what they are.

The figures are caught where they are saved (``Figure.savefig``), so each is checked as the
command wrote it, through the command's own code."""

from pathlib import Path
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.text import Text  # noqa: E402

from tpjb.cli import main  # noqa: E402

from conftest import disk_rotor_file  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def drawn_texts(fig):
    """The text artists a draw of ``fig`` (Agg) puts on the canvas, with the renderer: those
    whose ``draw`` runs with something to show (tick labels of ticks out of view are skipped
    by their axis, so only what is drawn counts)."""
    seen, draw = [], Text.draw

    def record(self, renderer):
        if self.get_visible() and self.get_text().strip():
            seen.append(self)
        return draw(self, renderer)

    # a closed figure (save_figure closes it) has lost its pyplot canvas: give it an Agg one
    canvas = FigureCanvasAgg(fig)
    Text.draw = record
    try:
        canvas.draw()
    finally:
        Text.draw = draw
    return seen, canvas.get_renderer()


def clipped_texts(fig, tol_px=1.0) -> list[str]:
    """The texts of ``fig`` whose window extent leaves the figure's (after an Agg draw)."""
    texts, renderer = drawn_texts(fig)
    box = fig.bbox
    out = []
    for t in texts:
        e = t.get_window_extent(renderer)
        if (e.x0 < box.x0 - tol_px or e.y0 < box.y0 - tol_px or e.x1 > box.x1 + tol_px
                or e.y1 > box.y1 + tol_px):
            out.append(f"{t.get_text()!r} at {e.bounds} outside {box.bounds}")
    return out


@pytest.fixture
def saved(monkeypatch):
    """{file name: Figure} of every figure saved while the test runs. The PNG itself is not
    rendered (its file is left empty): the check draws the figure once at the dpi it was saved
    with, which is all a test needs and halves its time."""
    figs = {}

    def catch(self, fname, *a, dpi=None, **kw):
        if dpi is not None:
            self.set_dpi(dpi)
        # tpjb.io.save_figure writes to a temporary ".NAME.png.XXXX.tmp" beside NAME.png
        figs[Path(str(fname)).name.lstrip(".").split(".png")[0] + ".png"] = self

    monkeypatch.setattr(Figure, "savefig", catch)
    yield figs
    for f in figs.values():
        plt.close(f)


def assert_no_clipped_text(figs, names):
    assert set(names) <= set(figs), sorted(figs)
    bad = {n: c for n, f in figs.items() if (c := clipped_texts(f))}
    assert not bad, bad


def _toml(d):
    from test_config import _toml

    return _toml(d)


def test_the_check_finds_a_label_off_the_figure():
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.set_ylabel("a label far too long to fit beside so small an axes\n" * 3)
    ax.set_xlabel("x")
    assert clipped_texts(fig)
    fig.tight_layout()
    ax.set_ylabel("y")
    assert not clipped_texts(fig)
    plt.close(fig)


# -- tpjb solve ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def tehd(tmp_path_factory):
    """The rig's TEHD case on a coarse mesh with a layered film (cross_film.png), solved by
    ``tpjb solve --plot``: (the result, the case file)."""
    from tpjb.fullmodel import load_case, solve_static

    import tomllib

    d = tomllib.loads((EXAMPLES / "test_rig_tehd.toml").read_text())
    d["solver"].update(n_theta=12, n_z=4)
    d["thermal"]["film_profile"] = "layers"
    cfg = tmp_path_factory.mktemp("tehd") / "case.toml"
    cfg.write_text(_toml(d))
    return solve_static(load_case(cfg)), cfg


def test_solve_plots_keep_their_text_inside(tehd, saved, tmp_path):
    from tpjb.fullmodel.plots import plot_fields

    plot_fields(tehd[0], tmp_path)  # what tpjb solve --plot writes
    assert_no_clipped_text(saved, ["pressure.png", "film_thickness.png", "film_fraction.png",
                                   "film_temperature.png", "pad_temperature.png",
                                   "deformation.png", "midlines.png", "cross_film.png"])


DIVERGING = {"coolwarm", "bwr", "seismic", "RdBu", "RdBu_r", "PiYG", "PRGn", "BrBG", "PuOr",
             "RdGy", "RdYlBu", "RdYlGn", "Spectral"}


def _deformation_mesh(result, shift_um):
    """The deformation map's meshes for the result's deformation shifted by ``shift_um``."""
    from dataclasses import replace

    from tpjb.fullmodel.plots import field_figures

    coupled = replace(result.coupled,
                      deformation_m=[d + shift_um * 1e-6 for d in result.coupled.deformation_m])
    for name, fig, meshes in field_figures(SimpleNamespace(**{
            k: getattr(result, k) for k in ("equilibrium", "bearing", "speed_rpm", "load_N",
                                            "eccentricity_ratio")}, coupled=coupled)):
        plt.close(fig)
        if name == "deformation":
            return meshes, np.concatenate([np.ravel(m.get_array()) for m in meshes])


def test_deformation_map_is_sequential_one_signed_and_diverging_about_zero_signed(tehd):
    result = tehd[0]
    d = np.concatenate(result.coupled.deformation_m) * 1e6
    assert d.max() < 0  # the rig's pads close the film everywhere: one-signed
    meshes, v = _deformation_mesh(result, 0.0)
    m = meshes[0]
    assert m.cmap.name not in DIVERGING
    assert (m.norm.vmin, m.norm.vmax) == pytest.approx((v.min(), v.max()))
    # the most negative deepest (a reversed sequential map: darker at its low end)
    assert sum(m.cmap(0.0)[:3]) < sum(m.cmap(1.0)[:3])
    meshes, v = _deformation_mesh(result, -(d.min() + d.max()) / 2)  # now both signs
    m = meshes[0]
    assert v.min() < 0 < v.max() and m.cmap.name in DIVERGING
    assert m.norm(0.0) == pytest.approx(0.5) and m.norm.vmin == -m.norm.vmax
    assert m.norm.vmax == pytest.approx(max(-v.min(), v.max()))
    meshes, v = _deformation_mesh(result, -d.min() + 1.0)  # all positive
    assert v.min() > 0 and meshes[0].cmap.name not in DIVERGING
    assert (meshes[0].norm.vmin, meshes[0].norm.vmax) == pytest.approx((v.min(), v.max()))


# -- tpjb transient --------------------------------------------------------------------------
def test_transient_plots_keep_their_text_inside(saved, tmp_path):
    from tpjb.fullmodel.film.motion import Transient
    from tpjb.fullmodel.transient import plot_transient

    t = np.linspace(0.0, 0.05, 60)
    n, s = t.size, np.sin(300 * t)
    tr = Transient(t, np.c_[3e-6 * s, -2e-5 + 1e-6 * s, 0 * t, 0 * t, *[1e-4 * s] * 10], None,
                   np.c_[[1.2e5 + 1e3 * s] * 5].T, None, None, 1e-3 + 0 * t, 4e-4 + 0 * t,
                   6e-4 + 0 * t, None, None, None, "ok", 0, 0, 0.0, 0)
    plot_transient(tr, tmp_path / "iso")
    tt = np.geomspace(1e-2, 3e3, 40)
    th = SimpleNamespace(t_s=np.r_[0.0, tt], status="ok", **{k: 50 + 10 * np.log1p(np.r_[0, tt])
                         for k in ("max_pad_temperature_C", "max_film_temperature_C",
                                   "journal_temperature_C")},
                         effective_clearance_m=np.full(n := tt.size + 1, 7e-5),
                         journal_growth_m=np.full(n, 1e-6), min_film_m=np.full(n, 2e-5),
                         eccentricity_ratio=np.full(n, 0.3), power_loss_W=np.full(n, 3e3),
                         supply_flow_m3_s=np.full(n, 1e-3))
    plot_transient(th, tmp_path / "thermal")
    assert_no_clipped_text(saved, ["journal.png", "pad_tilts.png", "sump_pressures.png",
                                   "flows.png", "temperatures.png", "clearance.png",
                                   "eccentricity.png", "power_flow.png"])


# -- tpjb rotor ------------------------------------------------------------------------------
def test_campbell_and_bode_keep_their_text_inside(saved, tmp_path):
    cfg = disk_rotor_file(tmp_path, "n_speeds = 30", "response_z_m = [0.5, 0.2]")
    assert main(["rotor", str(cfg), "--campbell", "--unbalance", "--plot", str(tmp_path)]) == 0
    assert_no_clipped_text(saved, ["campbell.png", "bode.png"])


def _runup(top_rpm=8000.0, t_end=0.5):
    """A run-up's series as ``plot_runup`` reads them: a synchronous orbit on a ramp to
    ``top_rpm``, sampled densely enough for its resampled FFT to run far past the content."""
    t = np.linspace(0.0, t_end, 4000)
    w = np.pi / 30 * (0.4 + 0.6 * t / t_end) * top_rpm
    angle = np.cumsum(w) * (t[1] - t[0])
    q = np.zeros((t.size, 8))
    q[:, 4], q[:, 5] = 5e-6 * np.cos(angle), -1e-5 + 5e-6 * np.sin(angle)
    tr = SimpleNamespace(t_s=t, q=q, speed_rad_s=w)
    s = SimpleNamespace(response_nodes=[1], rotor=SimpleNamespace(node_z=np.array([0.0, 0.3])))
    return tr, s


def test_runup_fft_axis_ends_near_its_content(saved, tmp_path):
    from tpjb.fullmodel.rotor.plots import plot_runup

    tr, s = _runup()
    plot_runup(tr, s, tmp_path / "runup.png")
    assert_no_clipped_text(saved, ["runup.png"])
    fft = saved["runup.png"].axes[2]
    line = fft.get_lines()[0]
    f, a = line.get_xdata(), line.get_ydata()
    assert f[-1] > 100 * 8000  # the spectrum itself runs far past the rotor's content
    top = fft.get_xlim()[1]
    # past the 1x content (the top speed) and its first harmonics, but not far past them
    assert 8000 < 3 * 8000 <= top <= 1.2 * max(3 * 8000, f[a >= 0.01 * a.max()].max())


# -- tpjb network simulate / optimise --------------------------------------------------------
def test_network_plots_keep_their_text_inside_and_label_the_events(saved, tmp_path):
    plant = str(EXAMPLES / "network_test_plant.toml")
    assert main(["network", "simulate", plant, "--plot", str(tmp_path)]) == 0
    assert main(["network", "optimise", plant, "--plot", str(tmp_path)]) == 0
    assert_no_clipped_text(saved, ["network_transient.png", "network_optimum.png"])
    top = saved["network_transient.png"].axes[0]
    assert {t.get_text() for t in top.texts} == {"trip pump_A at 1 s", "start pump_B at 4 s"}
    lines = {ln.get_xdata()[0] for ln in top.get_lines() if ln.get_xdata()[0] == ln.get_xdata()[-1]}
    assert lines == {1.0, 4.0}


def test_an_event_says_what_it_does():
    from tpjb.surrogates.network.dynamics import Event

    assert Event(2.0, "trip", "pump_A").label() == "trip pump_A at 2 s"
    assert Event(5.5, "set", "tank.temperature_C", 70.0).label() == \
        "set tank.temperature_C = 70 at 5.5 s"


# -- tpjb rom report / laws report / validate ------------------------------------------------
def test_rom_report_plots_keep_their_text_inside(saved, tmp_path):
    from tpjb.rom.report import plot_report

    rng = np.random.default_rng(0)
    keys = ["eccentricity_ratio", "supply_flow_m3_s", "power_loss_W", "max_pad_temperature_C",
            "Kyy_N_m", "Cyy_N_s_m"]
    truth = {k: rng.uniform(1, 2, (20, 1)) * 10.0 ** e for k, e in zip(keys, (-1, -3, 3, 1, 8, 5))}
    pred = {k: v * (1 + 1e-3 * rng.standard_normal(v.shape)) for k, v in truth.items()}
    rep = {"_pred": SimpleNamespace(outputs=pred), "_truth": truth,
           "targets": [{"output": k} for k in keys]}
    arrays = {"names": ["speed_rpm", "load_N", "supply_pressure_Pa", "supply_temperature_C"],
              "inputs": rng.uniform([3e3, 1e3, 1e5, 40], [1e4, 1e4, 1e6, 70], (20, 4))}
    plot_report(rep, arrays, tmp_path)
    assert_no_clipped_text(saved, ["predicted_vs_true.png", "error_vs_parameters.png"])


def test_laws_report_plots_keep_their_text_inside(saved, tmp_path):
    from tpjb.surrogates.laws.report import plot

    rng = np.random.default_rng(1)
    keys = ["supply_flow_m3_s", "power_loss_W", "eccentricity_ratio", "sump1_pressure_Pa",
            "Kxx_N_m"]
    truth = {"supply_flow_m3_s": rng.uniform(1e-3, 2e-3, 16), "power_loss_W": rng.uniform(
        1e3, 5e3, 16), "eccentricity_ratio": rng.uniform(0.1, 0.6, 16),
        "sump_pressure_Pa": rng.uniform(-1e4, 2e5, (16, 5)), "Kxx_N_m": rng.uniform(1e8, 3e8, 16)}
    pred = {k: (truth["sump_pressure_Pa"][:, 0] if k.startswith("sump") else truth[k]) * 1.01
            for k in keys}
    h = {"predictions": pred, "outputs": {k: {"max": 0.01} for k in keys}, "n_test": 16,
         "n_in_range": 12}
    laws = SimpleNamespace(laws_={k: None for k in keys})
    plot(laws, h, None, {"outputs": truth}, tmp_path)
    assert main(["laws", "report", str(EXAMPLES / "gejb200m05_laws.json"), "--measured",
                 "--plot", str(tmp_path)]) == 0
    assert_no_clipped_text(saved, ["laws_parity.png", "laws_flow_measured.png"])


def test_flow_rates_plot_keeps_its_text_inside(saved, tmp_path):
    """``tpjb validate flow-rates --plot``'s figure on two rows per temperature and a
    three-point sweep."""
    from tpjb.fullmodel.validation.flow_rates import (
        HOT_K, default_data, plot_flow_rates, read_rows, validate_flow_rates,
    )

    rows = read_rows(default_data())
    rows = [r for r in rows if r.temperature_K < HOT_K][:2] + \
        [r for r in rows if r.temperature_K >= HOT_K][:2]
    plot_flow_rates(validate_flow_rates(rows), tmp_path, n_sweep=3)
    assert_no_clipped_text(saved, ["flow_rates.png"])


# -- tpjb validate all -------------------------------------------------------------------------
def test_validation_error_plots_keep_their_text_inside(saved, tmp_path):
    import json

    from tpjb.workflows.validation import plot_errors

    report = json.loads((Path(__file__).resolve().parents[1] / "docs" / "validation"
                         / "report.json").read_text())
    for c in report["comparisons"]:
        plot_errors(c, tmp_path / f"{c['key']}.png")  # what tpjb validate all --out writes
    assert_no_clipped_text(saved, ["someya.png", "flow_rates.png", "pad_temperatures.png"])

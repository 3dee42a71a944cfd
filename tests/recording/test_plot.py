"""formation-ctrl plot (formation_ctrl.recording.plot): Fig. 4 (a)-(e) and (f) one panel per
entry of Θ̂ with the truth; several recordings overlaid, one labelled colour per run."""

from __future__ import annotations

import matplotlib.pyplot as plt

from formation_ctrl.cli import main
from formation_ctrl.recording import layout, read_recording
from formation_ctrl.recording.plot import fig4_figure


def test_panels_a_to_f(smoke_recordings) -> None:
    data = read_recording(smoke_recordings[0])
    fig = fig4_figure(data)
    titles = [ax.get_title() for ax in fig.axes]
    plt.close(fig)
    assert len(fig.axes) == 5 + layout.THETA_SIZE
    assert [t[:3] for t in titles[:5]] == ["(a)", "(b)", "(c)", "(d)", "(e)"]
    assert titles[5] == r"(f) $\hat\Theta_1$ = b c" and titles[-1].endswith("= m̄22")
    estimate, true = fig.axes[5].get_lines()[:2]
    assert estimate.get_ydata()[0] == data.theta_hat[0, data.focus_robot, 0]
    assert set(true.get_ydata()) == {data.theta_true[data.focus_robot, 0]}
    assert true.get_linestyle() == "--"


def test_overlay_labels_each_run(smoke_recordings) -> None:
    runs = [read_recording(path) for path in smoke_recordings]
    fig = fig4_figure(runs)
    legend = [text.get_text() for text in fig.axes[4].get_legend().get_texts()]
    colours = {line.get_color() for line in fig.axes[4].get_lines()}
    plt.close(fig)
    assert legend == ["smoke / seed 0 (short.rrd)", "smoke / seed 0 (long.rrd)"]
    assert len(colours) == 2


def test_plot_command_takes_several_recordings(smoke_recordings, tmp_path, capsys) -> None:
    out = tmp_path / "overlay.png"
    assert main(["plot", *map(str, smoke_recordings), "-o", str(out), "--all"]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

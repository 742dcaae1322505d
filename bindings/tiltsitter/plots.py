"""Flight plots like the paper's (Figs. 10-11): track coloured by airspeed, attitude vs
reference, actuator states with the phases and saturation shaded."""
import numpy as np

PHASE_COLOURS = {2: ("#f4c2c2", "take-off"), 3: ("#f5ecd0", "in flight"), 4: ("#c8e6c9", "landing")}


def _mpl():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _spans(mask, t):
    """(t0, t1) of every run of True in mask."""
    out, start = [], None
    for i, m in enumerate(mask):
        if m and start is None:
            start = i
        if not m and start is not None:
            out.append((t[start], t[i - 1]))
            start = None
    if start is not None:
        out.append((t[start], t[-1]))
    return out


def _shade(ax, log):
    t, ph = log["t"], log["phase"]
    for code, (colour, _) in PHASE_COLOURS.items():
        for a, b in _spans(ph == code, t):
            ax.axvspan(a, b, color=colour, alpha=0.6, lw=0)
    # Transitions: in flight with the pitch between hover and forward flight.
    pitch = np.degrees(log["pitch"])
    trans = (ph == 3) & (pitch < -20) & (pitch > -70)
    for a, b in _spans(trans, t):
        ax.axvspan(a, b, color="#ffcc80", alpha=0.5, lw=0)


def track(log, path):
    plt = _mpl()
    fig = plt.figure(figsize=(13, 5.4))
    # The 3D axes' height label stands right of its box: a gap keeps it off the top view's north label.
    gs = fig.add_gridspec(1, 2, width_ratios=[1.2, 1.0], wspace=0.22, left=0.0, right=0.93, bottom=0.1, top=0.9)
    ax = fig.add_subplot(gs[0], projection="3d")
    n, e, h, v = log["p_N"], log["p_E"], -log["p_D"], log["airspeed"]
    sc = ax.scatter(e, n, h, c=v, s=2, cmap="viridis")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_zlabel("height [m]")
    ax.set_title("track")
    ax2 = fig.add_subplot(gs[1])
    ax2.scatter(e, n, c=v, s=2, cmap="viridis")
    ax2.plot(log["ref_E"], log["ref_N"], "k--", lw=0.6, label="reference")
    ax2.set_aspect("equal", "datalim")
    ax2.set_xlabel("east [m]")
    ax2.set_ylabel("north [m]")
    ax2.set_title("top view")
    ax2.legend(loc="best", fontsize=8)
    fig.colorbar(sc, ax=ax2, label="airspeed [m/s]", fraction=0.05, pad=0.04)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def attitude(log, path):
    plt = _mpl()
    fig, axes = plt.subplots(3, 1, figsize=(11, 7), sharex=True)
    for ax, k in zip(axes, ["roll", "pitch", "yaw"]):
        _shade(ax, log)
        ax.plot(log["t"], np.degrees(log["meas_" + k]), lw=0.9, label="measured")
        ax.plot(log["t"], np.degrees(log["ref_" + k]), "--", lw=0.9, label="reference")
        ax.set_ylabel(f"{k} [deg]")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def actuators(log, path):
    plt = _mpl()
    fig, axes = plt.subplots(3, 1, figsize=(11, 7), sharex=True)
    groups = [("tilt", ["tilt_L", "tilt_R"], True, "tilt [deg]"),
              ("elevon", ["elevon_L", "elevon_R"], True, "elevon [deg]"),
              ("thrust", ["thrust_L", "thrust_R"], False, "thrust [N]")]
    for ax, (_, names, deg, label) in zip(axes, groups):
        _shade(ax, log)
        sat = np.zeros_like(log["t"], dtype=bool)
        for nme in names:
            y = log["act_" + nme]
            ax.plot(log["t"], np.degrees(y) if deg else y, lw=0.9, label=nme)
            sat |= log["sat_" + nme] > 0
        for a, b in _spans(sat, log["t"]):
            ax.axvspan(a, b, color="red", alpha=0.25, lw=0)
        ax.set_ylabel(label)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]  (pink take-off, beige flight, green landing, orange transition, red saturation)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

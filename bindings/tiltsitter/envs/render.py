"""rgb_array frames of the aircraft's pose and track: a top view and a side
view, drawn with matplotlib's Agg canvas (no window, no pyplot state)."""
from __future__ import annotations

import numpy as np

# The aircraft glyph is drawn this many times its real size (0.5 m span) so
# that it stays visible in a 10 m view.
GLYPH_SCALE = 4.0
_SPAN = 0.5
_LENGTH = 0.3


def _rot(q):
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


class Renderer:
    def __init__(self, width=480, height=240, view_radius=None):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.width, self.height = width, height
        self.view_radius = view_radius
        self.fig = Figure(figsize=(width / 80, height / 80), dpi=80)
        self.canvas = FigureCanvasAgg(self.fig)
        self.ax_top = self.fig.add_subplot(1, 2, 1)
        self.ax_side = self.fig.add_subplot(1, 2, 2)
        self.ax_top.set_title("top (E, N)", fontsize=8)
        self.ax_side.set_title("side (N, height)", fontsize=8)
        self.artists = {}
        for name, ax in (("top", self.ax_top), ("side", self.ax_side)):
            ax.tick_params(labelsize=6)
            ax.set_aspect("equal", adjustable="box")
            self.artists[name] = dict(
                track=ax.plot([], [], "-", color="0.6", lw=0.8)[0],
                wing=ax.plot([], [], "-", color="tab:blue", lw=2.0)[0],
                thrust=ax.plot([], [], "-", color="tab:red", lw=1.5)[0],
                target=ax.plot([], [], "x", color="tab:green", ms=6)[0],
            )
        self.ax_side.axhline(0.0, color="k", lw=0.8)
        self.fig.tight_layout()

    def frame(self, track, q_WB, target_W):
        """track: (T, 3) CG positions (NED, m), q_WB: (w, x, y, z), target_W: (3,)."""
        track = np.asarray(track, dtype=float).reshape(-1, 3)
        p = track[-1]
        R = _rot(q_WB) * GLYPH_SCALE
        wing = np.stack([p - R[:, 1] * _SPAN / 2, p + R[:, 1] * _SPAN / 2])
        thrust = np.stack([p, p - R[:, 2] * _LENGTH])
        # top: x = East, y = North; side: x = North, y = height (-Down)
        views = {"top": lambda a: (a[:, 1], a[:, 0]), "side": lambda a: (a[:, 0], -a[:, 2])}
        tgt = np.asarray(target_W, dtype=float).reshape(1, 3)
        r = self.view_radius or max(5.0, 1.2 * float(np.max(np.abs(track - tgt)) if len(track) else 5.0))
        for name, f in views.items():
            a = self.artists[name]
            a["track"].set_data(*f(track))
            a["wing"].set_data(*f(wing))
            a["thrust"].set_data(*f(thrust))
            a["target"].set_data(*f(tgt))
            cx, cy = f(tgt)
            ax = self.ax_top if name == "top" else self.ax_side
            ax.set_xlim(cx[0] - r, cx[0] + r)
            ax.set_ylim(cy[0] - r, cy[0] + r)
        self.canvas.draw()
        buf = np.asarray(self.canvas.buffer_rgba())
        return np.ascontiguousarray(buf[:, :, :3])

    def close(self):
        self.fig.clear()

"""A headless picture of the live view's 3D scene: the markers of one ``/navloop/view/scene`` message drawn
with matplotlib (no browser, no GPU), as Foxglove's 3D panel would place them.

    python tests/tools/render_scene.py BAG OUT.png [--at SECONDS] [--spacecraft mms1]

Left: the whole scene in km (Earth, the 3-Re and 15-Re spheres, trails, GPS SVs, lines to the tracked
SVs). Right: a close-up of one spacecraft, in metres about its true position: the 3-sigma ellipsoid of
its estimate, drawn from the marker's pose and scale (the full covariance's eigen-decomposition).
A bag recorded without the view gets the scene the view model makes from its records.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from msgs_py.view import (  # noqa: E402
    LINE_LIST,
    LINE_STRIP,
    SCENE_TOPIC,
    SPHERE,
    SPHERE_LIST,
    TEXT_VIEW_FACING,
    decode_scene,
)
from nodes.roles.view.ellipsoid import rotation  # noqa: E402


def scene_at(bag: Path, at: float | None) -> list[dict]:
    from nodes.bag.reader import raw_messages, topic_types
    from nodes.roles.view.command import scenario_of, view_of_bag

    scenes = (
        [(s, bytes(d)) for _, _, s, d in raw_messages(bag, {SCENE_TOPIC})]
        if SCENE_TOPIC in topic_types(bag)
        else [(s, d) for t, s, d in view_of_bag(bag, 600.0) if t == SCENE_TOPIC]
    )
    if at is not None:
        t0 = scenario_of(bag).epoch.ros_stamp()[0] * 10**9
        scenes = [x for x in scenes if x[0] - t0 <= at * 1e9] or scenes[:1]
    return decode_scene(scenes[-1][1])


def _pose(m: dict) -> tuple[np.ndarray, np.ndarray]:
    p = np.array([m["pose.position.x"], m["pose.position.y"], m["pose.position.z"]])
    q = [m["pose.orientation.x"], m["pose.orientation.y"], m["pose.orientation.z"], m["pose.orientation.w"]]
    return p, rotation(q)


def _ellipsoid(ax, m: dict, origin: np.ndarray, unit: float, wire: bool) -> None:
    p, r = _pose(m)
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 40), np.linspace(0, np.pi, 20))
    unit_sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], axis=-1)
    half = np.array([m["scale.x"], m["scale.y"], m["scale.z"]]) / 2
    x = (unit_sphere * half) @ r.T + (p - origin)
    x *= unit
    color = (m["color.r"], m["color.g"], m["color.b"])
    if wire:
        ax.plot_wireframe(
            x[..., 0], x[..., 1], x[..., 2], color=color, alpha=max(m["color.a"] * 3, 0.15), lw=0.3
        )
    else:
        ax.plot_surface(x[..., 0], x[..., 1], x[..., 2], color=color, alpha=m["color.a"], lw=0)


def draw_scene(ax, markers: list[dict]) -> None:
    for m in markers[1:]:  # the first is the DELETEALL
        p, r = _pose(m)
        color = (m["color.r"], m["color.g"], m["color.b"])
        pts = np.array(m["points"]).reshape(-1, 3) @ r.T + p if m["points"] else np.zeros((0, 3))
        if m["type"] == SPHERE and not m["ns"].endswith("3sigma"):
            _ellipsoid(ax, m, np.zeros(3), 1.0, wire=m["color.a"] < 0.5)
        elif m["type"] == LINE_STRIP:
            ax.plot(*pts.T, color=color, lw=1.0)
        elif m["type"] == LINE_LIST:
            for a, b in pts.reshape(-1, 2, 3):
                ax.plot(*np.stack([a, b]).T, color=color, lw=0.4, alpha=m["color.a"])
        elif m["type"] == SPHERE_LIST:
            ax.scatter(*pts.T, color=color, s=4)
        elif m["type"] == TEXT_VIEW_FACING:
            ax.text(*p, "  " + m["text"], color=color, fontsize=9)
    lim = 170_000
    ax.set(xlim=(-lim, lim), ylim=(-lim, lim), zlim=(-lim, lim), xlabel="x km", ylabel="y km", zlabel="z km")
    ax.set_box_aspect((1, 1, 1))


def draw_close_up(ax, markers: list[dict], spacecraft: str) -> None:
    by_ns = {m["ns"]: m for m in markers}
    truth, sigma = by_ns.get(f"{spacecraft}/truth"), by_ns.get(f"{spacecraft}/3sigma")
    if truth is None or sigma is None:
        ax.set_title(f"{spacecraft}: no estimate yet")
        return
    origin = _pose(truth)[0]
    _ellipsoid(ax, sigma, origin, 1e3, wire=False)
    est = (_pose(sigma)[0] - origin) * 1e3
    ax.scatter(0, 0, 0, color="k", s=20, label="truth")
    ax.scatter(*est, color="r", s=20, label="estimate")
    half = 0.6e3 * max(sigma["scale.x"], sigma["scale.y"], sigma["scale.z"])
    ax.set(
        xlim=(-half, half), ylim=(-half, half), zlim=(-half, half), xlabel="x m", ylabel="y m", zlabel="z m"
    )
    ax.set_box_aspect((1, 1, 1))
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(
        f"{spacecraft}: estimate and its 3-sigma ellipsoid (EME2000 axes, m about the truth)", fontsize=9
    )


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bag", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--at", type=float, help="the last scene at or before this model time (s)")
    parser.add_argument("--spacecraft", default="mms1")
    args = parser.parse_args()
    markers = scene_at(args.bag, args.at)
    fig = plt.figure(figsize=(13, 6.2))
    draw_scene(fig.add_subplot(1, 2, 1, projection="3d"), markers)
    draw_close_up(fig.add_subplot(1, 2, 2, projection="3d"), markers, args.spacecraft)
    stamp = markers[0]["header.stamp.sec"]
    fig.suptitle(f"navloop live view, /navloop/view/scene at stamp {stamp} s (GPS)", fontsize=10)
    fig.savefig(args.out, dpi=90)
    print(f"{args.out}: {len(markers) - 1} markers")


if __name__ == "__main__":
    main()

"""Meshcat scene and animation: a self-contained HTML whose recorded frames follow the plan, rendered headless.

The HTML's scene and animation are read back by decoding its embedded Meshcat
commands (base64 msgpack data URIs) with the small decoder below.
"""

from __future__ import annotations

import base64
import re
import shutil
import struct
import subprocess
import sys
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from drakevia import InputError, SchemaError
from drakevia.model.loading import load_model
from drakevia.sim.scene import SceneSpec
from drakevia.viz.playback import (
    GRAVITY_M_S2,
    BallFlight,
    animate,
    build_scene,
    export_html,
    serve,
)

CHROMIUM = "/usr/bin/chromium"
FPS = 60.0
# Outside URLs allowed in Meshcat's bundled page: none is fetched when the page loads.
ALLOWED_URLS = (
    "https://cdn.jsdelivr.net/npm/@webxr-input-profiles/",  # VR mode: controller models
    "https://immersiveweb.dev/",  # VR mode: "WEBXR NOT AVAILABLE" link
    "http://www.w3.org/1999/xhtml",  # an XML namespace name, never fetched
    "https://developer.mozilla.org/",  # console warning text (gamepads)
    "https://beej.us/",  # source comment (gamepads)
)


# ------------------------------------------------------------ msgpack decoding
def _unpack(buf: bytes, i: int = 0):
    b = buf[i]
    i += 1
    if b <= 0x7F or b >= 0xE0:
        return (b if b <= 0x7F else b - 0x100), i
    if 0x80 <= b <= 0x9F:
        return _items(buf, i, b & 0x0F, b <= 0x8F)
    if 0xA0 <= b <= 0xBF:
        return buf[i:i + (b & 0x1F)].decode(), i + (b & 0x1F)
    if b in (0xC0, 0xC2, 0xC3):
        return {0xC0: None, 0xC2: False, 0xC3: True}[b], i
    width = {0xC4: 1, 0xC5: 2, 0xC6: 4, 0xC7: 1, 0xC8: 2, 0xC9: 4, 0xD9: 1, 0xDA: 2, 0xDB: 4,
             0xDC: 2, 0xDD: 4, 0xDE: 2, 0xDF: 4}
    if b in width:
        n = int.from_bytes(buf[i:i + width[b]], "big")
        i += width[b]
        if b in (0xDC, 0xDD, 0xDE, 0xDF):
            return _items(buf, i, n, b >= 0xDE)
        if b in (0xD9, 0xDA, 0xDB):
            return buf[i:i + n].decode(), i + n
        skip = 1 if b in (0xC7, 0xC8, 0xC9) else 0  # ext: a type byte, then data
        return bytes(buf[i + skip:i + skip + n]), i + skip + n
    if 0xD4 <= b <= 0xD8:
        n = 1 << (b - 0xD4)
        return bytes(buf[i + 1:i + 1 + n]), i + 1 + n
    fmt = {0xCA: ">f", 0xCB: ">d", 0xCC: ">B", 0xCD: ">H", 0xCE: ">I", 0xCF: ">Q",
           0xD0: ">b", 0xD1: ">h", 0xD2: ">i", 0xD3: ">q"}[b]
    return struct.unpack_from(fmt, buf, i)[0], i + struct.calcsize(fmt)


def _items(buf: bytes, i: int, n: int, is_map: bool):
    out: list = []
    for _ in range(2 * n if is_map else n):
        value, i = _unpack(buf, i)
        out.append(value)
    return (dict(zip(out[::2], out[1::2])) if is_map else out), i


def _commands(html: str) -> list[dict]:
    out = []
    for blob in re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html):
        raw = base64.b64decode(blob)
        msg, end = _unpack(raw)
        assert end == len(raw)
        out.append(msg)
    return out


def _tracks(commands: list[dict]) -> dict[tuple[str, str], dict[int, list[float]]]:
    """{(path, ".position" | ".quaternion"): {frame: value}} of the recorded animation."""
    anims = [c for c in commands if c["type"] == "set_animation"]
    assert len(anims) == 1, "one recorded animation"
    out = {}
    for anim in anims[0]["animations"]:
        assert anim["clip"]["fps"] == FPS
        for track in anim["clip"]["tracks"]:
            out[anim["path"], track["name"]] = {int(k["time"]): k["value"] for k in track["keys"]}
    return out


# --------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def plans(ground, air):
    return {"ground": ground, "air": air}


@pytest.fixture(scope="module")
def html(plans, tmp_path_factory):
    out = tmp_path_factory.mktemp("html")
    return {kind: export_html(p, out / "nested" / f"{kind}.html") for kind, p in plans.items()}


@pytest.fixture(scope="module")
def commands(html):
    return {kind: _commands(path.read_text()) for kind, path in html.items()}


# ------------------------------------------------------------------------ tests
def test_import_does_not_load_drake():
    code = "import sys, drakevia.viz.playback; print([m for m in ('pydrake', 'matplotlib', 'meshcat') if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_html_is_self_contained(html, capsys):
    for kind, path in html.items():
        text = path.read_text()
        with capsys.disabled():
            print(f"\n{kind} kick HTML {path.name}: {path.stat().st_size} bytes ({path.stat().st_size / 1e6:.2f} MB)")
        assert text.lstrip().lower().startswith("<!doctype html") or text.lstrip().startswith("<html")
        assert not re.search(r"<script[^>]*\bsrc\s*=\s*[\"']?https?:", text, re.IGNORECASE)
        assert not re.search(r"<link[^>]*\bhref\s*=\s*[\"']?https?:", text, re.IGNORECASE)
        literals = re.findall(r"fetch\(\s*[\"'`]([^\"'`]*)", text)
        assert literals and all(url.startswith("data:") for url in literals), {u[:40] for u in literals}
        urls = set(re.findall(r"https?://[^\s\"'`<>)]+", text))
        assert all(url.startswith(ALLOWED_URLS) for url in urls), urls - {u for u in urls if u.startswith(ALLOWED_URLS)}
        assert not list(path.parent.glob(".*.tmp")), "no temporary file left"


def test_scene_objects_to_scale(plans, commands):
    scene = SceneSpec()
    for kind, cmds in commands.items():
        p = plans[kind]
        objects = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
        moves = {c["path"]: np.reshape(c["matrix"], (4, 4)).T for c in cmds if c["type"] == "set_transform"}
        assert objects["/drakevia/ball"]["geometries"][0]["radius"] == p.ball["radius_m"]
        c = np.array(p.ball["centre_m"])
        post = objects["/drakevia/goal/left_post"]["geometries"][0]
        assert post["height"] == pytest.approx(scene.goal_height_m + 0.01)
        left, right = moves["/drakevia/goal/left_post"][:3, 3], moves["/drakevia/goal/right_post"][:3, 3]
        assert left[0] == right[0] == pytest.approx(c[0] + scene.goal_distance_m)
        assert left[1] - right[1] - 2 * post["radiusTop"] == pytest.approx(scene.goal_width_m), "inner mouth width"
        assert moves["/drakevia/goal/crossbar"][2, 3] - post["radiusTop"] == pytest.approx(scene.goal_height_m)
        assert any(path.startswith("/drake/visualizer/") for path in objects), "the robot's URDF geometry"
        if kind == "air":
            box = objects["/drakevia/obstacle"]["geometries"][0]
            assert (box["width"], box["height"], box["depth"]) == (
                scene.obstacle_thickness_m, scene.obstacle_width_m, scene.obstacle_height_m)
            front = moves["/drakevia/obstacle"][0, 3] - scene.obstacle_thickness_m / 2
            assert front == pytest.approx(c[0] + scene.obstacle_distance_m)
        else:
            assert "/drakevia/obstacle" not in objects, "no obstacle for a ground kick"


def test_recorded_robot_follows_the_exact_trajectory(plans, commands):
    model = load_model()
    for kind, p in plans.items():
        tracks = _tracks(commands[kind])
        foot = tracks["/drake/visualizer/hoap3/right_foot", ".position"]
        frames = sorted(foot)
        assert frames == list(range(len(frames)))
        traj = p.trajectory()
        for k in (0, 13, int(p.t_via[0] * FPS), 61, int(p.tf * FPS)):
            q = traj.value(k / FPS)[0]
            expected, _ = model.frame_pose("right_foot", q)
            np.testing.assert_allclose(foot[k], expected, atol=1e-9, err_msg=f"{kind} frame {k}")
        # Held at the end posture after tf, while the ball is still on its way.
        end, _ = model.frame_pose("right_foot", np.array(p.end_positions_rad))
        np.testing.assert_allclose(foot[frames[-1]], end, atol=1e-9)


def test_animation_joint_angles_equal_the_trajectory(plans):
    p = plans["ground"]
    kick = build_scene(p, fps=30)
    anim = animate(p, kick, fps=30)
    assert anim.fps == 30 and np.allclose(np.diff(anim.times_s), 1 / 30)
    for k in (0, 7, 24, 45):
        np.testing.assert_allclose(anim.q_rad[k], p.trajectory().value(anim.times_s[k])[0], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(kick.plant.GetPositions(kick.plant_context)[kick.q_index], anim.q_rad[-1])
    with pytest.raises(InputError, match="fps = 60.0 is invalid: expected the frame rate the scene was built with"):
        animate(p, kick, fps=60.0)


@pytest.mark.parametrize("kind", ["ground", "air"])
def test_ball_flight_reaches_the_goal_line(plans, commands, kind):
    p, scene = plans[kind], SceneSpec()
    ball = _tracks(commands[kind])["/drakevia/ball", ".position"]
    frames = np.array(sorted(ball))
    xyz = np.array([ball[k] for k in frames])
    c, v = np.array(p.ball["centre_m"]), np.array(p.impact["velocity_m_s"])
    goal_x = c[0] + scene.goal_distance_m
    assert xyz[-1, 0] == pytest.approx(goal_x, abs=1e-12), "the last frame is at the goal line"
    assert frames[-1] / FPS >= p.t_via[0] + scene.goal_distance_m / v[0] - 1e-12
    before = frames / FPS <= p.t_via[0]
    np.testing.assert_array_equal(xyz[before], np.tile(c, (before.sum(), 1)))
    dt = frames / FPS - p.t_via[0]
    flying = (dt > 0) & (xyz[:, 0] < goal_x - 1e-9)  # frames held at the goal line may sit 1 ulp short of it
    np.testing.assert_allclose(xyz[flying, :2], c[:2] + dt[flying, None] * v[:2], atol=1e-12)
    if kind == "ground":
        np.testing.assert_array_equal(xyz[:, 2], c[2])
    else:
        parabola = c[2] + v[2] * dt - 0.5 * GRAVITY_M_S2 * dt ** 2
        np.testing.assert_allclose(xyz[flying, 2], np.maximum(parabola[flying], p.ball["radius_m"]), atol=1e-12)
        assert xyz[:, 2].max() > c[2] + 0.01, "an air kick lifts the ball"
    flight = BallFlight.from_plan(p)
    assert flight.positions([flight.t_goal_s])[0, 0] == pytest.approx(goal_x)


def _chromium() -> str:
    if not (Path(CHROMIUM).is_file() or shutil.which("chromium")):
        pytest.fail(f"{CHROMIUM} is missing: install the Debian package with "
                    "`apt-get update && apt-get install -y chromium` (CI installs it in .ci/run)")
    return CHROMIUM if Path(CHROMIUM).is_file() else shutil.which("chromium")


def test_renders_in_headless_chromium(html, tmp_path):
    import matplotlib.image

    shot = tmp_path / "shot.png"
    # One retry, with a fresh profile, if the browser itself hangs: headless chromium's virtual-time
    # screenshot hung once in a full CI run (120 s) where the same page rendered in 12 s alone.
    for attempt in (1, 2):
        cmd = [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
               "--disable-background-networking", "--disable-component-update", "--disable-sync",
               f"--user-data-dir={tmp_path / f'profile{attempt}'}", f"--screenshot={shot}", "--window-size=800,600",
               "--virtual-time-budget=5000", html["air"].resolve().as_uri()]
        try:
            proc = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=120)
            break
        except subprocess.TimeoutExpired:
            if attempt == 2:
                raise
    assert shot.is_file(), f"no screenshot (exit {proc.returncode}): {proc.stderr[-2000:]}"
    img = matplotlib.image.imread(shot)[..., :3]
    assert img.shape == (600, 800, 3)
    colours = np.unique((img * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 200 and img.std() > 0.05, "blank page"
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    assert ((r > 0.8) & (g > 0.3) & (g < 0.7) & (b < 0.25)).sum() > 20, "the orange ball is drawn"
    assert ((g > r + 0.15) & (g > b + 0.15)).sum() > 10_000, "the green pitch is drawn"


def test_serve_prints_the_url_and_serves(plans, capsys):
    kick = serve(plans["ground"], block=False, fps=20)
    url = kick.meshcat.web_url()
    assert url.startswith("http://") and url in capsys.readouterr().out
    with urllib.request.urlopen(url, timeout=10) as response:
        assert response.status == 200


def test_bad_input_is_named(plans, tmp_path):
    from dataclasses import replace

    p = plans["ground"]
    with pytest.raises(InputError, match="html path = .* is invalid: expected a file name for the HTML"):
        export_html(p, tmp_path)
    with pytest.raises(InputError, match="fps = 0 is invalid"):
        build_scene(p, fps=0)
    with pytest.raises(SchemaError, match="plan.urdf = '/nonexistent.urdf' is invalid"):
        build_scene(replace(p, urdf="/nonexistent.urdf"))
    with pytest.raises(SchemaError, match="plan.support_frame = 'nope' is invalid: expected a frame of hoap3.urdf"):
        build_scene(replace(p, support_frame="nope"))
    backward = replace(p, impact=dict(p.impact, velocity_m_s=[-1.0, 0.0, 0.0]))
    with pytest.raises(InputError, match=r"plan.impact.velocity_m_s = \[-1.0, 0.0, 0.0\] is invalid"):
        BallFlight.from_plan(backward)
    assert not list(tmp_path.iterdir())

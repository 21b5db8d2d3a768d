"""The 3D view: its data from the model, the command line, and the page in headless
Chromium (scene contents, tip read back from the scene, screenshots)."""

import base64
import io
import json
import re

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.dynamics import load_model
from flexarm.errors import FlexarmError
from flexarm.report.view import FRAME_BUDGET, build_scene, view_fragment, view_head, write_view
from flexarm.report.view.page import page_html, scene_json
from flexarm.report.view.scene import arm_track, default_scale, geometry
from flexarm.sim.simulator import ArmSimulator
from tests._browser import browser_context, playwright_missing

DT = 0.01


@pytest.fixture(scope="module")
def gifu():
    return load_model("gifu-3dof")


def _step_run(model, seconds, joint=1, rate=0.4, t_step=0.2):
    """The servo arm from rest with a velocity-command step on one joint (it swings and
    sways)."""
    sim = ArmSimulator(model)
    K = int(round(seconds / DT))
    q0 = sim.rest_state()[: model.nq]
    U = np.zeros((K, model.n_joints)) + model.rest_input(q0)[None, :]
    U[int(round(t_step / DT)):, joint] += rate
    return sim.run(U, DT)


@pytest.fixture(scope="module")
def step_log(gifu):
    return _step_run(gifu, 2.0)


@pytest.fixture(scope="module")
def circle_run():
    """A short piece of the paper's circle under IK + P: its set-up and LoopLog."""
    from flexarm.control import JointPController
    from flexarm.experiments import circle_setup
    from flexarm.experiments.config import CircleConfig

    s = circle_setup.setup(CircleConfig(periods=0.2, settle=0.3))
    return s, s.run(JointPController(s.reference, kp=3.0), s.sensors())


@pytest.fixture(scope="module")
def circle_loop(circle_run):
    """The model, the LoopLog and the tip path of :func:`circle_run`."""
    from flexarm.trajectory import DelayedTrajectory

    s, log = circle_run
    return s.model, log, DelayedTrajectory(s.circle, s.settle)


def _arrays(arm):
    return {k: np.frombuffer(base64.b64decode(arm[k]), "<f8" if k == "t" else "<f4")
            for k in ("t", "links", "tip", "tip_d", "reference") if arm[k] is not None}


# ---------------------------------------------------------------- data (no browser)
def test_track_is_the_models_arm(gifu, step_log):
    tr = arm_track(gifu, step_log)
    assert tr.t.size == len(step_log) and tr.stride == 1
    k = 150
    q = step_log.q[k]
    assert np.linalg.norm(tr.tip[k] - gifu.tip_position(q)) < 1e-12
    rigid = gifu.tip_position(gifu.join(q[:3]))
    assert np.linalg.norm(tr.tip_d[k] - (gifu.tip_position(q) - rigid)) < 1e-12
    assert np.linalg.norm(tr.links[k, -1, -1] - tr.tip[k]) < 1e-12  # link 2 ends at the tip
    assert np.linalg.norm(tr.tip_d[k]) > 1e-3  # the arm bends (mm), the view shows it
    # the payload sits on the tip, joint 3 (elbow) on the end of link 1
    kinds = [b["kind"] for b in geometry(gifu).bodies]
    assert kinds == ["counterweight", "hub", "counterweight", "payload"]
    assert np.allclose(tr.bodies[k, 3], tr.tip[k])
    assert np.allclose(tr.joints[k, 2], tr.links[k, 0, -1])


def test_loop_log_and_simulation_log_give_the_same_view(circle_loop):
    """A LoopLog keeps theta in q and the modal coordinates in delta; the view reads both."""
    model, log, ref = circle_loop
    a = build_scene(model, log, reference=ref, scale=5)
    b = build_scene(model, log.to_simulation_log(), reference=ref, scale=5)
    assert a["arms"][0]["links"] == b["arms"][0]["links"]
    arr = _arrays(a["arms"][0])
    assert np.allclose(arr["reference"].reshape(-1, 3), ref.sample(log.t)[0], atol=1e-6)


def test_one_reference_per_log(circle_loop):
    model, log, ref = circle_loop
    data = build_scene(model, {"P": log, "other": log}, reference={"P": ref}, max_frames=20)
    assert [a["reference"] is not None for a in data["arms"]] == [True, False]
    with pytest.raises(FlexarmError, match=r"unknown logs \['Q'\]"):
        build_scene(model, {"P": log}, reference={"Q": ref})


def test_wrong_robot_is_refused_naming_both(gifu, step_log):
    small = load_model("planar-2link")
    with pytest.raises(FlexarmError, match=f"{gifu.nq} coordinates.*'planar-2link' has nq = "
                       f"{small.nq}"):
        build_scene(small, step_log)
    bad = _step_run(gifu, 0.1)
    bad.tip[5] += [0.0, 0.0, 0.002]  # same nq, but not this robot's tip
    with pytest.raises(FlexarmError, match="tip column differs.*2 mm"):
        build_scene(gifu, bad)


def test_default_magnification_makes_the_largest_deflection_a_tenth_of_the_reach(gifu,
                                                                                   step_log):
    tr = arm_track(gifu, step_log)
    reach = geometry(gifu).reach
    assert abs(reach - (0.569 + 0.57)) < 1e-12
    K = default_scale([tr], reach)
    d = np.max(np.linalg.norm(tr.links_d, axis=-1))
    steps = [m * 10.0**e for e in range(-1, 5) for m in (1, 2, 5)]
    nxt = min(s for s in steps if s > K)
    assert K in steps and K * d <= 0.1 * reach < nxt * d
    assert build_scene(gifu, step_log)["scale"] == K
    rigid = arm_track(gifu, _zero_modes(step_log))
    assert default_scale([rigid], reach) == 1.0


def _zero_modes(log):
    from dataclasses import replace

    q = log.q.copy()
    q[:, log.n_joints:] = 0.0
    return replace(log, q=q, tip=None)


def test_long_logs_are_decimated_and_the_page_stays_small(gifu):
    from dataclasses import replace

    log = _step_run(gifu, 10.0)  # 10 s at 100 Hz
    tr = arm_track(gifu, log, max_frames=FRAME_BUDGET // 2)
    assert tr.t.size == 1001  # two such logs on a page are kept in full
    page = page_html(scene_json([tr, replace(tr, label="again")], geometry(gifu), gifu, 10.0),
                     "two runs")
    assert len(page.encode()) < 5e6  # two arms; one arm is smaller still
    dec = build_scene(gifu, log, max_frames=250)["arms"][0]
    t = _arrays(dec)["t"]
    assert dec["stride"] == 4 and t[-1] == log.t[-1] and np.allclose(np.diff(t)[:-1], 0.04)
    # self-contained: nothing fetched from anywhere
    assert not re.search(r"""(src|href)=["']?(https?:|//)""", page)
    assert "<script src" not in page and "import(" not in page


def test_log_that_ends_in_nan_is_shown_up_to_there(gifu, step_log):
    from dataclasses import replace

    q = step_log.q.copy()
    q[120:] = np.nan
    tr = arm_track(gifu, replace(step_log, q=q, tip=None))
    assert tr.t.size == 120 and tr.truncated_at == pytest.approx(step_log.t[120])


def test_bad_scale_and_reference(gifu, step_log):
    with pytest.raises(FlexarmError, match="scale"):
        build_scene(gifu, step_log, scale=0.5)
    with pytest.raises(FlexarmError, match=r"\(201, 3\)"):
        build_scene(gifu, step_log, reference=np.zeros((10, 3)))


# ---------------------------------------------------------------- command line
def test_cli_view_writes_the_page(step_log, tmp_path, capsys):
    log = step_log.save(tmp_path / "run.csv")
    ref = tmp_path / "ref.csv"
    np.savetxt(ref, np.column_stack([step_log.t, step_log.tip]), delimiter=",",
               header="t,x,y,z", comments="")
    out = tmp_path / "v.html"
    rc = main(["view", str(log), "--out", str(out), "--reference", str(ref), "--json"])
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    assert s["view"] == str(out) and out.stat().st_size == s["bytes"]
    assert s["logs"][0]["frames"] == len(step_log) and s["scale"] >= 1
    rc = main(["view", str(log), "--compare", str(step_log.save(tmp_path / "run.npz")),
               "--scale", "7", "--out", str(tmp_path), "--json"])
    s = json.loads(capsys.readouterr().out)
    assert rc == 0 and s["scale"] == 7 and [a["label"] for a in s["logs"]] == ["run.csv",
                                                                               "run.npz"]
    assert (tmp_path / "view.html").is_file()


@pytest.mark.parametrize("argv, message", [
    (["--robot", "planar-2link"], "robot 'planar-2link' has nq = 6"),
    (["--out", "FILE/v.html"], "is a file, not a folder"),
    (["--scale", "0.5"], "--scale must be in"),
    (["--reference", "nope.csv"], "--reference 'nope.csv': file not found"),
])
def test_cli_view_user_errors_exit_2_with_one_line(step_log, tmp_path, capsys, argv, message):
    log = step_log.save(tmp_path / "run.npz")
    (tmp_path / "FILE").write_text("x")
    argv = [a.replace("FILE", str(tmp_path / "FILE")) for a in argv]
    rc = main(["view", str(log), *argv])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and message in err and len(err.splitlines()) == 1


def test_simulate_view_writes_the_view_beside_the_log(tmp_path, capsys):
    rc = main(["simulate", "--step", "2:0.3@0.1", "--duration", "0.5", "--out", str(tmp_path),
               "--view", "--json"])
    s = json.loads(capsys.readouterr().out)
    assert rc == 0 and s["view"] == str(tmp_path / "view.html")
    page = (tmp_path / "view.html").read_text()
    data = json.loads(re.search(r'id="flexarm-view-data">(.*?)</script>', page).group(1))
    assert data["arms"][0]["frames"] == s["samples"] == 51


# ---------------------------------------------------------------- in the browser
SKIP = playwright_missing()


def browser(test):
    """Mark a test as needing headless Chromium; skip it with the reason when absent."""
    return pytest.mark.browser(pytest.mark.skipif(SKIP is not None, reason=SKIP or "")(test))


def _open(ctx, url):
    page = ctx.new_page()
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    # offline: the page itself is the only thing loaded (file:, inline data: and blob: only)
    page.on("request", lambda r: None if r.url.startswith(("file:", "data:", "blob:"))
            else errors.append(f"network request {r.url}"))
    page.goto(url)
    page.wait_for_function("window.flexarmViews && window.flexarmViews.length > 0 && "
                           "window.flexarmViews.every(v => v.ready)")
    return page, errors


def _canvas(page, t):
    """Canvas pixels (H, W, 3) after seeking to t, and the tip's pixel position."""
    from PIL import Image

    url, xy = page.evaluate("""t => { const v = window.flexarmViews[0]; v.seek(t); v.render();
        const p = v.arms[0].tipMarker.position.clone().project(v.camera);
        const c = v.renderer.domElement;
        const xy = [(p.x + 1) / 2 * c.width, (1 - p.y) / 2 * c.height];
        return [c.toDataURL('image/png'), xy]; }""", t)
    img = Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGB")
    return np.asarray(img, dtype=int), np.array(xy)


@browser
def test_page_in_headless_chromium(gifu, step_log, tmp_path):
    path = write_view(gifu, step_log, tmp_path / "view.html")
    with browser_context(tmp_path / "profile") as ctx:
        page, errors = _open(ctx, path.as_uri())
        v = "window.flexarmViews[0]"
        assert page.evaluate(f"{v}.webgl")
        counts = page.evaluate(f"""['link', 'joint', 'hub', 'counterweight', 'payload', 'tip']
            .map(k => {v}.meshes(k).length)""")
        assert counts == [gifu.n_links, gifu.n_joints, 1, 2, 1, 1]
        page.click(".fv-play")  # plays in real time
        page.wait_for_function(f"{v}.time() > 0.2")
        page.click(".fv-play")
        t_paused = page.evaluate(f"{v}.time()")
        page.wait_for_timeout(150)
        assert page.evaluate(f"{v}.time()") == t_paused
        # scrubbing to a logged time puts the scene's tip where the model puts it
        page.evaluate(f"{v}.setScale(1)")
        for k in (0, 37, 120, 200):
            tip = page.evaluate(f"{v}.seek({float(step_log.t[k])!r}); {v}.tip(0)")
            assert np.linalg.norm(np.array(tip) - gifu.tip_position(step_log.q[k])) < 1e-6
        # between two samples: linear interpolation in time
        tm = 0.5 * (step_log.t[80] + step_log.t[81])
        tip = np.array(page.evaluate(f"{v}.seek({float(tm)!r}); {v}.tip(0)"))
        expect = 0.5 * (gifu.tip_position(step_log.q[80]) + gifu.tip_position(step_log.q[81]))
        assert np.linalg.norm(tip - expect) < 1e-6
        # magnified: tip + (K - 1) (tip - rigid tip), the true error and time on screen
        K = 25.0
        q = step_log.q[150]
        page.evaluate(f"{v}.setScale({K})")
        tip = np.array(page.evaluate(f"{v}.seek({float(step_log.t[150])!r}); {v}.tip(0)"))
        true, rigid = gifu.tip_position(q), gifu.tip_position(gifu.join(q[:3]))
        assert np.linalg.norm(tip - (true + (K - 1) * (true - rigid))) < 1e-6 * K
        text = page.inner_text(".fv-info") + page.inner_text(".fv-scale-text")
        assert "t = 1.500 s" in text and "\u00d725.0" in text
        # each link mesh is the bent centre line: the middle of its cross-sections (4 corners
        # each) is p + (K - 1) (p - p_rigid) of the model's centre line at every station
        from flexarm.dynamics.centreline import Centrelines

        lines = Centrelines(gifu, 21)
        p, p0 = lines(q[None])[0][0], lines(gifu.join(q[:3])[None])[0][0]
        drawn = np.array(page.evaluate(f"""{v}.meshes('link').map(m =>
            Array.from(m.geometry.attributes.position.array))""")).reshape(2, 21, 4, 3)
        assert np.abs(drawn.mean(axis=2) - (p + (K - 1) * (p - p0))).max() < 1e-6 * K
        # the drawn link 2 is curved, not a straight bar between its ends: its middle sits
        # off its chord by K times the model's bend, well above the tolerance above
        mid = drawn[1].mean(axis=1)

        def off_chord(c):
            return np.linalg.norm(c[10] - 0.5 * (c[0] + c[-1]))

        assert off_chord(mid) == pytest.approx(K * off_chord(p[1]), abs=1e-6 * K)
        assert K * off_chord(p[1]) > 10 * 1e-6 * K
        assert f"tip deflection {np.linalg.norm(true - rigid) * 1e3:.2f} mm" in text
        # a screenshot at two times differs where the arm moved, not elsewhere
        page.evaluate(f"{v}.setScale(1)")
        a, pa = _canvas(page, 0.0)
        b, pb = _canvas(page, 2.0)
        changed = np.any(np.abs(a - b) > 30, axis=2)
        assert np.linalg.norm(pa - pb) > 40  # the tip moved on screen
        for p in (pa, pb):
            x, y = np.round(p).astype(int)
            assert changed[y - 6:y + 7, x - 6:x + 7].mean() > 0.3
        assert changed.mean() < 0.1
        # the mouse orbits the camera (drag) and zooms (wheel)
        cam = f"{v}.camera.position.toArray()"
        c0 = np.array(page.evaluate(cam))
        box = page.locator("canvas").bounding_box()
        cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(cx, cy)
        page.mouse.down()
        page.mouse.move(cx + 120, cy + 30, steps=5)
        page.mouse.up()
        c1 = np.array(page.evaluate(cam))
        target = np.array(page.evaluate(f"{v}.controls.target.toArray()"))
        assert np.linalg.norm(c1 - c0) > 0.05
        assert np.linalg.norm(c1 - target) == pytest.approx(np.linalg.norm(c0 - target))
        page.mouse.wheel(0, -400)
        page.wait_for_timeout(100)
        assert np.linalg.norm(np.array(page.evaluate(cam)) - target) < np.linalg.norm(c1 - target)
        assert errors == []


@browser
def test_compare_and_fragments_in_headless_chromium(gifu, step_log, circle_loop, tmp_path):
    other = _step_run(gifu, 1.5, joint=2, rate=-0.3)
    path = write_view(gifu, {"up": step_log, "down": other}, tmp_path / "cmp.html")
    model, loop, ref = circle_loop
    # two views on one page, the way a report embeds them
    doc = ("<!DOCTYPE html><html><head>" + view_head() + "</head><body>"
           + view_fragment(model, loop, dom_id="ik", reference=ref)
           + view_fragment(gifu, step_log, dom_id="step") + "</body></html>")
    (tmp_path / "two.html").write_text(doc)
    with browser_context(tmp_path / "profile") as ctx:
        page, errors = _open(ctx, path.as_uri())
        v = "window.flexarmViews[0]"
        assert page.evaluate(f"{v}.meshes('link').length") == 2 * gifu.n_links
        # both arms ghosted (see-through); a view of one arm draws it opaque
        look = """k => window.flexarmViews[k].meshes('link').map(m =>
            m.material.transparent ? m.material.opacity : 1)"""  # opacity works if transparent
        assert all(0 < o < 1 for o in page.evaluate(look, 0))
        # the second arm ends earlier and holds its last frame
        page.evaluate(f"{v}.setScale(1)")
        tip = page.evaluate(f"{v}.seek(2.0); {v}.tip(1)")
        assert np.linalg.norm(np.array(tip) - gifu.tip_position(other.q[-1])) < 1e-6
        assert page.locator(".fv-legend input").count() == 2
        page.locator(".fv-legend input").nth(1).uncheck()
        assert page.evaluate(f"{v}.arms[1].group.visible") is False
        page2, errors2 = _open(ctx, (tmp_path / "two.html").as_uri())
        assert page2.evaluate("window.flexarmViews.map(v => v.root.id)") == ["ik", "step"]
        assert page2.evaluate(look, 0) == [1.0] * gifu.n_links
        st = page2.evaluate("window.flexarmViews[0].seek(0.35); window.flexarmViews[0].status(0)")
        k = int(np.argmin(np.abs(loop.t - 0.35)))
        assert abs(loop.t[k] - 0.35) < 1e-9
        assert st["error"] == pytest.approx(
            np.linalg.norm(loop.tip[k] - ref.sample(loop.t[k])[0]), abs=1e-6)
        assert errors == [] and errors2 == []


@browser
def test_page_controls_in_headless_chromium(gifu, step_log, tmp_path):
    """The controls a person uses, through the page (not the script API): the default
    magnification on screen at load, the time scrubber, the speed selector (on the page's
    fake clock: 1 s of clock plays speed x 1 s of log), the magnification slider, pan with
    the right mouse button, and the tip error against a reference in the text."""
    ref = np.column_stack([step_log.t, step_log.tip]) + [0.0, 0.0, 0.0, 0.003]  # 3 mm above
    path = write_view(gifu, step_log, tmp_path / "view.html", reference=ref[:, 1:])
    K0 = build_scene(gifu, step_log)["scale"]
    v = "window.flexarmViews[0]"

    def slide(cls, value):
        page.evaluate(f"""x => {{ const i = {v}.root.querySelector('{cls}'); i.value = x;
            i.dispatchEvent(new Event('input', {{bubbles: true}})); }}""", value)

    with browser_context(tmp_path / "profile") as ctx:
        page, errors = _open(ctx, path.as_uri())
        page.clock.install(time=0)
        page.reload()
        page.wait_for_function(f"window.flexarmViews && {v} && {v}.ready")
        page.clock.pause_at(10_000)
        assert K0 > 1 and page.evaluate(f"{v}.scale()") == K0
        assert f"bending \u00d7{K0:.1f}" == page.inner_text(".fv-scale-text")
        # scrubber: a time from the slider, the arm and the text follow, playback stops
        page.click(".fv-play")
        slide(".fv-time", 1.234)
        assert page.evaluate(f"{v}.time()") == pytest.approx(1.234)
        assert not page.evaluate(f"{v}.playing()")
        text = page.inner_text(".fv-info")
        assert text.startswith("t = 1.234 s of 2.00 s") and "tip error 3.00 mm" in text
        # speed: the log advances speed x the clock (less one 16 ms frame to start)
        for speed in ("2", "0.25"):
            page.select_option(".fv-speed", speed)
            page.evaluate(f"{v}.seek(0.0)")
            page.click(".fv-play")
            page.clock.run_for(1000)
            page.click(".fv-play")
            played = page.evaluate(f"{v}.time()")  # within the 2 s log: no wrap
            assert page.evaluate(f"{v}.speed()") == float(speed)
            assert played == pytest.approx(float(speed), rel=0.05), speed
        # magnification slider (log scale): 10^1.5 on screen and in the drawn tip
        slide(".fv-scale", 1.5)
        K = 10 ** 1.5
        assert page.evaluate(f"{v}.scale()") == pytest.approx(K)
        assert page.inner_text(".fv-scale-text") == f"bending \u00d7{K:.1f}"
        k = 150
        tip = np.array(page.evaluate(f"{v}.seek({float(step_log.t[k])!r}); {v}.tip(0)"))
        q = step_log.q[k]
        true, rigid = gifu.tip_position(q), gifu.tip_position(gifu.join(q[:3]))
        assert np.linalg.norm(tip - (true + (K - 1) * (true - rigid))) < 1e-6 * K
        # pan: a right-button drag moves the orbit point and the camera by the same step
        target = f"{v}.controls.target.toArray()"
        cam = f"{v}.camera.position.toArray()"
        t0, c0 = np.array(page.evaluate(target)), np.array(page.evaluate(cam))
        box = page.locator("canvas").bounding_box()
        cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(cx, cy)
        page.mouse.down(button="right")
        page.mouse.move(cx + 100, cy + 40, steps=5)
        page.mouse.up(button="right")
        t1, c1 = np.array(page.evaluate(target)), np.array(page.evaluate(cam))
        assert np.linalg.norm(t1 - t0) > 0.02
        assert np.allclose(c1 - c0, t1 - t0, atol=1e-9)
        assert errors == []


def test_default_camera_direction_and_grid(gifu, step_log):
    """z up against gravity; an arm moving in the yz plane is seen across it from the
    front-left (+x, +y), 20 deg above; a flat arm from 50 deg; the grid squares are round."""
    from flexarm.report.view.scene import default_view

    data = build_scene(gifu, step_log)
    d, up = np.array(data["view"]["direction"]), np.array(data["view"]["up"])
    assert np.allclose(up, [0, 0, 1])
    assert d[0] > 0.5 and d[1] > 0.2 and np.degrees(np.arcsin(d[2])) == pytest.approx(20)
    assert np.degrees(np.arccos(d[0] / np.hypot(d[0], d[1]))) == pytest.approx(35)
    assert data["grid"]["cell"] == 0.1
    flat = np.array([[np.cos(a), np.sin(a), 0.01 * np.sin(3 * a)] for a in np.linspace(0, 6, 50)])
    el = default_view(flat, [0, 0, -9.81])["direction"][2]
    assert el == pytest.approx(np.sin(np.radians(50)))
    # up is against gravity (planar-2link moves in its vertical xy plane, gravity -y)
    v = default_view(flat, [0, -9.81, 0])
    assert np.allclose(v["up"], [0, 1, 0]) and abs(v["direction"][2]) > 0.5  # across the plane


@browser
def test_camera_frames_the_whole_motion(gifu, step_log, tmp_path):
    """The base, the elbow and the tip project inside the canvas (with a margin, below the
    text) at every scrubbed time, after resizes, and again after an orbit and 'reset view';
    the framed motion fills the free part of the canvas."""
    path = write_view(gifu, step_log, tmp_path / "view.html")
    v = "window.flexarmViews[0]"
    project = f"""() => {{ const v = {v}, T = window.THREE, c = v.renderer.domElement;
        const r = c.getBoundingClientRect(), hud = v.root.querySelector('.fv-hud');
        const pts = [[0, 0, 0], v.arms[0].jointMeshes[2].position.toArray(), v.tip(0)];
        return {{ w: r.width, h: r.height, hud: hud.getBoundingClientRect().bottom - r.top,
                 xy: pts.map(p => {{ const q = new T.Vector3(...p).project(v.camera);
                   return [(q.x + 1) / 2 * r.width, (1 - q.y) / 2 * r.height, q.z]; }}) }}; }}"""

    def inside(page, margin=15, below_text=True):
        s = page.evaluate(project)
        top = s["hud"] if below_text else margin
        for x, y, z in s["xy"]:
            assert margin <= x <= s["w"] - margin and top < y <= s["h"] - margin, s
            assert -1 < z < 1
        return s

    with browser_context(tmp_path / "profile", 1200, 800) as ctx:
        page, errors = _open(ctx, path.as_uri())
        times = [0.0, 0.5, 0.9, 1.3, float(step_log.t[-1])]
        spans = []
        for t in times:
            page.evaluate(f"{v}.seek({t})")
            s = inside(page)
            spans.append(np.array([p[:2] for p in s["xy"]]))
        # the motion fills the free window in one direction (to within the margins)
        allp = np.vstack(spans)
        w_used = np.ptp(allp[:, 0]) / (s["w"] - 60)
        h_used = np.ptp(allp[:, 1]) / (s["h"] - s["hud"] - 45)
        assert max(w_used, h_used) > 0.6, (w_used, h_used)
        home = np.array(page.evaluate(f"{v}.camera.position.toArray()"))
        for w, h in ((600, 800), (1200, 450), (1200, 800)):
            page.set_viewport_size({"width": w, "height": h})
            page.wait_for_timeout(150)
            for t in times:
                page.evaluate(f"{v}.seek({t})")
                inside(page)
        assert np.allclose(page.evaluate(f"{v}.camera.position.toArray()"), home, atol=1e-9)
        # orbit away, resize (keeps the user's direction, scales the distance), reset
        box = page.locator("canvas").bounding_box()
        cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(cx, cy)
        page.mouse.down()
        page.mouse.move(cx - 150, cy + 20, steps=5)
        page.mouse.up()
        moved = np.array(page.evaluate(f"{v}.camera.position.toArray()"))
        assert np.linalg.norm(moved - home) > 0.05
        page.set_viewport_size({"width": 700, "height": 800})
        page.wait_for_timeout(150)
        inside(page, margin=0, below_text=False)
        page.set_viewport_size({"width": 1200, "height": 800})
        page.wait_for_timeout(150)
        page.click(".fv-reset")
        assert np.allclose(page.evaluate(f"{v}.camera.position.toArray()"), home, atol=1e-9)
        inside(page)
        # a larger magnification is framed again (untouched view): the tip stays inside
        page.evaluate(f"{v}.setScale(200); {v}.seek(0.3)")
        inside(page)
        assert errors == []


# ---------------------------------------------------------------- the report's views
def _report_with_views(circle_run, tmp_path):
    """A report of two circle 'experiments' carrying views: three controllers (one the
    faster P gain, so the views differ), IK + P met twice."""
    from flexarm.control import JointPController
    from flexarm.experiments.result import ExperimentResult
    from flexarm.report.html import render_report

    s, log = circle_run
    fast = s.run(JointPController(s.reference, kp=12.0), s.sensors())
    v = s.views({"IK + P": log, "P, kp = 12": fast})
    a = ExperimentResult("ik", views={"IK + P": v["IK + P"]})
    b = ExperimentResult("dsfb", views={"P, kp = 12": v["P, kp = 12"],
                                        "IK + P": s.views({"IK + P": fast})["IK + P"],
                                        "P again": v["IK + P"]})
    page = render_report([a, b], {"ik": "one", "dsfb": "two"})
    path = tmp_path / "report.html"
    path.write_text(page)
    return s, log, fast, v, page, path


def test_circle_views_hold_the_run_at_50_hz(circle_run):
    """CircleSetup.views: every second sample of the 100 Hz loop, the ideal circle after
    the hold as the reference, the label in the legend."""
    from flexarm.experiments.circle_setup import VIEW_POINTS, VIEW_RATE_HZ

    s, log = circle_run
    data = s.views({"IK + P": log})["IK + P"]
    arm = _arrays(data["arms"][0])
    assert data["n_points"] == VIEW_POINTS and data["arms"][0]["label"] == "IK + P"
    assert np.allclose(np.diff(arm["t"])[:-1], 1.0 / VIEW_RATE_HZ)
    assert arm["t"][0] == log.t[0] and arm["t"][-1] == pytest.approx(log.t[-1], abs=0.011)
    ref = s.circle.sample(arm["t"] - s.settle)[0]
    hold = arm["t"] < s.settle
    ref[hold] = s.circle.sample(np.zeros(1))[0][0]
    assert np.allclose(arm["reference"].reshape(-1, 3), ref, atol=1e-6)


def test_report_has_one_view_per_controller(circle_run, tmp_path):
    s, log, fast, v, page, _ = _report_with_views(circle_run, tmp_path)
    blocks = dict(re.findall(r'<script type="application/json" id="([\w-]+)-data">(.*?)</script>',
                             page))
    ids = list(blocks)
    assert ids == ["view-1-ik-p", "view-2-p-kp-12", "view-3-p-again"]  # IK + P once: the first
    assert page.count("three.js licence") == 1 and page.count('role=tab class=fv-tab') == 3
    data = [json.loads(b.replace("<\\/", "</")) for b in blocks.values()]
    # the first experiment's IK + P, not the second's (the faster run)
    assert data[0]["arms"][0]["links"] == v["IK + P"]["arms"][0]["links"]
    assert data[1]["arms"][0]["links"] == v["P, kp = 12"]["arms"][0]["links"]
    scale = min(v["IK + P"]["scale"], v["P, kp = 12"]["scale"])
    assert [d["scale"] for d in data] == [scale] * 3
    assert re.search(r'id="view-1-ik-p-pane">', page)
    assert re.search(r'id="view-2-p-kp-12-pane" hidden>', page)
    assert not re.search(r"""(src|href)=["']?(https?:|//)""", page)  # offline


def test_report_without_views_has_no_view_section(tmp_path):
    from flexarm.experiments.result import ExperimentResult
    from flexarm.report.html import render_report

    page = render_report([ExperimentResult("link")], {})
    assert "id=views" not in page and "three.js" not in page


@browser
def test_report_views_switch_in_headless_chromium(circle_run, tmp_path):
    """The tabs show one view at a time, carry time and magnification over, and the view
    switched to draws the arm (non-background pixels in its canvas)."""
    s, log, fast, v, page, path = _report_with_views(circle_run, tmp_path)
    ink = """id => { const v = window.flexarmViews.find(w => w.root.id === id); v.render();
        const c = v.renderer.domElement, g = document.createElement('canvas');
        g.width = c.width; g.height = c.height;
        const x = g.getContext('2d'); x.drawImage(c, 0, 0);
        const d = x.getImageData(0, 0, g.width, g.height).data;
        let n = 0;  // pixels away from the background #f4f6f8
        for (let i = 0; i < d.length; i += 4)
          if (Math.abs(d[i] - 244) + Math.abs(d[i + 1] - 246) + Math.abs(d[i + 2] - 248) > 60) n++;
        return [n / (d.length / 4), c.clientWidth, c.clientHeight]; }"""
    with browser_context(tmp_path / "profile", 1100, 900) as ctx:
        pg, errors = _open(ctx, path.as_uri())
        assert pg.evaluate("window.flexarmViews.length") == 3
        shown = "id => !document.getElementById(id + '-pane').hidden"
        assert pg.evaluate(shown, "view-1-ik-p") and not pg.evaluate(shown, "view-2-p-kp-12")
        frac, w, h = pg.evaluate(ink, "view-1-ik-p")
        assert w > 500 and h > 300 and 0.005 < frac < 0.5
        pg.evaluate("window.flexarmViews[0].setScale(3); window.flexarmViews[0].seek(0.6)")
        pg.click(".fv-tab >> nth=1")
        assert pg.evaluate(shown, "view-2-p-kp-12") and not pg.evaluate(shown, "view-1-ik-p")
        assert pg.evaluate("document.querySelector('.fv-tab[aria-selected=true]').textContent") \
            == "P, kp = 12"
        b = "window.flexarmViews[1]"
        assert pg.evaluate(f"{b}.time()") == pytest.approx(0.6)
        assert pg.evaluate(f"{b}.scale()") == pytest.approx(3.0)
        pg.wait_for_timeout(150)  # its resize observer sizes the canvas
        frac, w, h = pg.evaluate(ink, "view-2-p-kp-12")
        assert w > 500 and h > 300 and 0.005 < frac < 0.5
        # the view shown is the faster run: its tip where that log has it at 0.6 s
        pg.evaluate(f"{b}.setScale(1)")
        k = int(np.argmin(np.abs(fast.t - 0.6)))
        tip = np.array(pg.evaluate(f"{b}.seek({float(fast.t[k])!r}); {b}.tip(0)"))
        assert np.linalg.norm(tip - fast.tip[k]) < 1e-6
        # playing carries over too
        pg.evaluate(f"{b}.play()")
        pg.click(".fv-tab >> nth=2")
        assert pg.evaluate("window.flexarmViews[2].playing()")
        assert not pg.evaluate(f"{b}.playing()")
        assert errors == []

"""The replay page's 3-D view in headless Chromium (driven over the DevTools protocol): on a made-up run
whose every record is known, the scene holds the right boxes, obstacles, robots (at the logged
positions and attitudes), goals and collision marks at the page's time; the slider, play, orbit, zoom,
pan, reset-camera and view switch work; screenshots show the robots where they are; the page raises no
error. Then a real run's page loads the same way.
Usage: replay3d_check.py CHROMIUM MRNAV_BINARY SOURCE_DIR   (exit status: the number of failures, capped)"""
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, HERE)
from chromium_cdp import Chromium, ProtocolError  # noqa: E402

ROBOT_COLOURS = ["#1f77b4", "#2ca02c", "#9467bd"]  # robot_colour(0..2), render_canvas.cpp
KIND_COLOURS = {"static": "#d90d0d", "dynamic": "#ff7f0e", "teammate": "#ffd21f", "ground": "#6b3d1c",
                "boundary": "#d6007a"}  # the page's KINDS
failures = 0


def ok(msg):
    print("ok   " + msg)


def fail(msg):
    global failures
    failures += 1
    print("FAIL " + msg)


def check(cond, msg):
    (ok if cond else fail)(msg)
    return cond


# ---- the made-up run ----
DURATION_S = 10.0
# Only robots 0 and 1 collide: they fly on, so their marks are not hidden inside them later.
COLLISIONS = [(2.0, 0, "static", 0), (3.0, 1, "dynamic", 0), (4.0, 0, "teammate", 1), (5.0, 1, "ground", -1),
              (6.0, 0, "boundary", -1)]
GOALS = [(0.0, 0, "assigned", (3, -1, 1)), (9.5, 0, "reached", None), (1.0, 1, "assigned", (1, 3, 1.5)),
         (6.0, 1, "reached", None), (2.0, 2, "assigned", (-1.5, 1, 2))]


def quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def robot_state(i, t):
    """Robot 0 flies +x pitched nose-down, robot 1 flies +y yawed 90 degrees, robot 2 hovers turning."""
    if i == 0:
        return (-3 + 0.6 * t, -1.0, 1.0), (math.cos(0.15), 0.0, math.sin(0.15), 0.0)
    if i == 1:
        return (1.0, -3 + 0.6 * t, 1.5), (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))
    yaw = (math.cos(0.25 * t), 0.0, 0.0, math.sin(0.25 * t))
    return (-1.5, 1.0, 0.8), quat_mul(yaw, (math.cos(0.1), math.sin(0.1), 0.0, 0.0))


def obstacle_state(j, t):
    """Obstacle 0 crosses the north side high up; obstacle 1 is there from t = 5 s only."""
    if j == 0:
        return (-3 + 0.6 * t, 3.0, 2.5), (0.6, 0.6, 0.6)
    return ((3.5, 2.0, 0.5), (0.8, 0.8, 1.0)) if t >= 5 else None


def write_log(path):
    ns = lambda t: int(round(t * 1e9))
    f3 = lambda v: " ".join("%.6f" % c for c in v)
    lines = ["# mrnav event log v1", "# scenario made_up_3d", "# seed 1", "# modules lh,mh,sh", "# robots 3",
             "# workspace -5 -5 0 5 5 3", "# robot_size 0.5 0.5 0.3"]
    for k, b in enumerate([(-3.3, 3.7, 0, -2.7, 4.3, 2.5), (-0.3, 3.7, 0, 0.3, 4.3, 2.5), (2.7, 3.7, 0, 3.3, 4.3, 2.5),
                           (3.7, -0.3, 0, 4.3, 0.3, 1.5)]):
        lines.append("W %d %s" % (k, f3(b)))
    events = []
    for s in range(int(DURATION_S * 10) + 1):
        t = s / 10
        for i in range(3):
            p, q = robot_state(i, t)
            events.append((ns(t), "S %d %d %s 0 0 0 %s 0 0 0 0 0 0" % (ns(t), i, f3(p), f3(q))))
        if s % 5 == 0:
            for j in range(2):
                o = obstacle_state(j, t)
                if o:
                    events.append((ns(t), "O %d %d %s %s" % (ns(t), j, f3(o[0]), f3(o[1]))))
    for t, i, what, g in GOALS:
        events.append((ns(t), "T %d %d %d %s %s" % (ns(t), i, i, what, f3(g if g else robot_state(i, t)[0]))))
    for t, i, kind, other in COLLISIONS:
        events.append((ns(t), "C %d %d %s %d %s" % (ns(t), i, kind, other, f3(robot_state(i, t)[0]))))
    events.sort(key=lambda e: e[0])
    with open(path, "w") as f:
        f.write("\n".join(lines + [e[1] for e in events]) + "\n")


# ---- what the scene should hold at time t (from the records above, independently of the page) ----
def expected_goals(t):
    goal = {}
    for gt, i, what, _ in sorted(GOALS, key=lambda g: g[0]):
        if gt <= t:
            goal[i] = what == "assigned"
    return sum(goal.values())


def expected_marks(t):
    out = {}
    for ct, _, kind, _ in COLLISIONS:
        if ct <= t:
            out[kind] = out.get(kind, 0) + 1
    return out


def expected_obstacles(t):
    frame = math.floor(t * 2 + 1e-9) / 2  # obstacle samples every 0.5 s
    return sum(1 for j in range(2) if obstacle_state(j, frame))


def same_attitude(a, b, tol):
    return min(max(abs(x - y) for x, y in zip(a, b)), max(abs(x + y) for x, y in zip(a, b))) <= tol


def check_poses(poses, t, tol_m, tol_q, what):
    if not check(len(poses) == 3, "%s: %d robot poses in the scene (3 robots)" % (what, len(poses))):
        return
    for i, pose in enumerate(poses):
        p, q = robot_state(i, t)
        dp = max(abs(a - b) for a, b in zip(pose[:3], p))
        shown = "(%.2f, %.2f, %.2f) q (%.3f, %.3f, %.3f, %.3f)" % tuple(pose)
        logged = "(%.2f, %.2f, %.2f) q (%.3f, %.3f, %.3f, %.3f)" % (tuple(p) + tuple(q))
        check(dp <= tol_m and same_attitude(pose[3:], q, tol_q),
              "%s: robot %d at %s; the log says %s" % (what, i, shown, logged))


def check_scene(b, t, what, tol_m=0.006, tol_q=0.0015):
    s = b.js("window.mrnavReplay3d")
    if not check(s is not None, "%s: the page publishes window.mrnavReplay3d" % what):
        return None
    check(abs(s["t"] - t) < 1e-6, "%s: the scene is at t = %.3f s (expected %.3f)" % (what, s["t"], t))
    check(s["statics"] == 4, "%s: %d static boxes in the scene (4 W records)" % (what, s["statics"]))
    check(s["robots"] == 3, "%s: %d robots in the scene" % (what, s["robots"]))
    check(s["obstacles"] == expected_obstacles(t), "%s: %d dynamic obstacles shown (%d present in the log)"
          % (what, s["obstacles"], expected_obstacles(t)))
    check(s["goals"] == expected_goals(t), "%s: %d goals shown (expected %d)" % (what, s["goals"], expected_goals(t)))
    check(s["marks"] == expected_marks(t),
          "%s: collision marks %s (expected %s)" % (what, s["marks"], expected_marks(t)))
    trail = 3 * (math.floor(t * 10 + 1e-9) + 1)  # every sample so far: the page's default trail is 20 s
    check(s["trailPoints"] == trail, "%s: trails have %d points (expected %d)" % (what, s["trailPoints"], trail))
    check_poses(s["robotPoses"], t, tol_m, tol_q, what)
    return s


# ---- pixels ----
def colour_stats(png, colours):
    out = subprocess.run(["bash", os.path.join(HERE, "render_pngstat.sh"), png] + colours, capture_output=True,
                         text=True)
    stats = {}
    for line in out.stdout.splitlines():
        w = line.split()
        if w and w[0] == "colour":
            stats[w[1]] = (int(w[3]), float(w[5]), float(w[7]))
        elif w and w[0] == "dominant":
            stats["dominant"] = (w[1], int(w[3]))
    return stats


def canvas_rect(b, selector):
    return b.js("(() => { const e = document.querySelector('%s'); if (!e || !e.offsetParent) return null;"
                " const r = e.getBoundingClientRect(); return [r.x, r.y, r.width, r.height]; })()" % selector)


def check_screenshot(b, png, what, marks=()):
    rect = canvas_rect(b, "#view3d canvas")
    b.screenshot(png, rect)
    st = colour_stats(png, ROBOT_COLOURS + [KIND_COLOURS[k] for k in marks])
    top, n = st.get("dominant", ("?", rect[2] * rect[3]))
    check(n < 0.8 * rect[2] * rect[3], "%s: the 3-D view is not blank: its most frequent colour %s covers %.0f %%"
          % (what, top, 100.0 * n / (rect[2] * rect[3])))
    for c in ROBOT_COLOURS:
        n = st.get(c, (0,))[0]
        check(n >= 40, "%s: robot colour %s on %d pixels" % (what, c, n))
    for k in marks:
        n = st.get(KIND_COLOURS[k], (0,))[0]
        check(n >= 8, "%s: %s collision mark colour %s on %d pixels" % (what, k, KIND_COLOURS[k], n))
    return st


# ---- the checks in the browser ----
def check_slider(b, t0, shot0, tmp):
    """A click on the slider's track at 75 % moves the page's time there and the robots with it."""
    r = canvas_rect(b, "#slider")
    b.click(r[0] + 0.75 * r[2], r[1] + r[3] / 2)
    t = float(b.js("document.body.dataset.t"))
    if not check(5.5 <= t <= 9.0, "slider clicked at 75 %%: the page's time went from %.2f to %.2f s" % (t0, t)):
        return t
    check_scene(b, t, "after the slider", tol_m=0.01, tol_q=0.01)
    st = check_screenshot(b, os.path.join(tmp, "slider.png"), "after the slider")
    for i in (0, 1):  # the robots that fly
        c = ROBOT_COLOURS[i]
        if shot0.get(c, (0,))[0] and st.get(c, (0,))[0]:
            moved = math.hypot(st[c][1] - shot0[c][1], st[c][2] - shot0[c][2])
            check(moved > 15, "robot %d moved %.0f pixels on the screen after the slider" % (i, moved))
    # From above, every mark shows a face towards the light, in its kind's exact colour.
    choose(b, "camsel", "above")
    check_screenshot(b, os.path.join(tmp, "above.png"), "from above", marks=tuple(expected_marks(t)))
    return t


def check_play(b, t0):
    before = b.js("window.mrnavReplay3d.robotPoses")
    b.js("(() => { const s = document.getElementById('slider'); s.value = %f; s.dispatchEvent(new Event('input')); })()"
         % t0)
    b.js("document.getElementById('play').click()")
    played = b.wait_for("window.mrnavReplay3d.t > %f" % (t0 + 0.3), timeout_s=10)
    b.js("document.getElementById('play').click()")
    s = b.js("window.mrnavReplay3d")
    check(played, "playing: the 3-D scene's time went from %.2f to %.2f s" % (t0, s["t"]))
    check(s["robotPoses"][0] != before[0], "playing moved robot 0 in the scene")


def camera_of(b):
    return b.js("window.mrnavReplay3d.camera")


def check_camera(b):
    """Orbit (left drag), zoom (wheel) and pan (right drag) move the camera; reset puts it back."""
    home = camera_of(b)
    r = canvas_rect(b, "#view3d canvas")
    cx, cy = r[0] + r[2] / 2, r[1] + r[3] / 2
    b.drag(cx, cy, cx + 150, cy - 40)
    orbit = camera_of(b)
    check(orbit[:3] != home[:3] and orbit[3:] == home[3:],
          "orbit: the camera moved around its target: %s -> %s" % (home, orbit))
    dist = lambda c: math.dist(c[:3], c[3:])
    b.wheel(cx, cy, -400)
    zoom = camera_of(b)
    check(dist(zoom) < dist(orbit) - 0.1, "zoom: the camera came closer (%.2f -> %.2f m)" % (dist(orbit), dist(zoom)))
    b.drag(cx, cy, cx + 80, cy, button="right")
    pan = camera_of(b)
    check(pan[3:] != zoom[3:], "pan: the camera's target moved: %s -> %s" % (zoom[3:], pan[3:]))
    r = canvas_rect(b, "#resetcam")
    b.click(r[0] + r[2] / 2, r[1] + r[3] / 2)
    back = camera_of(b)
    check(max(abs(a - c) for a, c in zip(back, home)) < 1e-3, "reset camera: back at %s (was %s)" % (back, home))


def choose(b, select, value):
    """Picks an option of a <select> as a user would (its change event fires)."""
    b.js("(() => { const s = document.getElementById('%s'); s.value = '%s'; s.dispatchEvent(new Event('change')); })()"
         % (select, value))
    b.frame()


def set_view(b, view):
    choose(b, "viewsel", view)


def check_views(b):
    set_view(b, "both")
    r2, r3 = canvas_rect(b, "#view"), canvas_rect(b, "#view3d canvas")
    check(r2 is not None and r3 is not None and r2[2] > 100 and r3[2] > 100 and r3[0] >= r2[0] + r2[2] - 1,
          "view 'top + 3-D': the 2-D view %s and the 3-D view %s side by side" % (r2, r3))
    set_view(b, "top")
    check(canvas_rect(b, "#view3d canvas") is None and canvas_rect(b, "#view") is not None,
          "view 'top': the 3-D view is hidden, the 2-D view shown")
    check(b.js("document.body.dataset.robotsDrawn") == "3", "view 'top': the 2-D view drew 3 robots")
    set_view(b, "3d")
    check(canvas_rect(b, "#view") is None and canvas_rect(b, "#view3d canvas") is not None,
          "view '3-D': only the 3-D view shown")


def check_no_errors(b, what):
    page = b.js("window.mrnavErrors") or []
    errors = b.errors + page
    check(not errors, "%s: no JavaScript error%s" % (what, "" if not errors else ": " + "; ".join(errors[:3])))


def check_made_up_run(b, page, tmp):
    b.load("file://%s?view=3d&t=3" % page)
    check_no_errors(b, "made-up run, t = 3 s")
    others = [u for u in b.requests if not u.startswith("file://" + page)]
    check(b.requests and not others, "the page asked for nothing but itself (%d request(s)%s)"
          % (len(b.requests), ": " + ", ".join(others[:3]) if others else ""))
    s = b.js("window.mrnavReplay3d") or {}
    check(bool(s.get("webgl")) and s.get("calls", 0) > 10 and s.get("triangles", 0) > 100,
          "WebGL renders: %s, %s draw calls, %s triangles" % (s.get("webgl"), s.get("calls"), s.get("triangles")))
    if check_scene(b, 3.0, "t = 3 s") is None:
        return
    shot0 = check_screenshot(b, os.path.join(tmp, "t3.png"), "t = 3 s", marks=("static",))
    t = check_slider(b, 3.0, shot0, tmp)
    check_play(b, min(t, 8.0))
    check_camera(b)
    check_views(b)
    legend = b.js("[...document.querySelectorAll('#legend [data-kind]')].map(e => e.dataset.kind)")
    check(all(k in legend for k in ("static", "dynamic", "teammate", "ground", "boundary")),
          "the legend lists the collision kinds %s" % legend)
    check_no_errors(b, "made-up run, after the interactions")


def check_unknown_kind(b, page, tmp):
    """A collision kind the page does not know gets the default colour and a legend row of its own."""
    text = open(page).read()
    novel = os.path.join(tmp, "novel.html")
    with open(novel, "w") as f:
        f.write(text.replace(',"boundary",', ',"novel",', 1))
    b.load("file://%s?view=3d&t=9" % novel)
    check_no_errors(b, "unknown collision kind")
    marks = (b.js("window.mrnavReplay3d") or {}).get("marks", {})
    check(marks.get("novel") == 1 and "boundary" not in marks, "unknown collision kind: marks %s" % marks)
    legend = b.js("[...document.querySelectorAll('#legend [data-kind]')].map(e => e.dataset.kind)")
    check("novel" in legend, "unknown collision kind: the legend lists it: %s" % legend)


def check_real_run(b, mrnav, src, tmp):
    run = os.path.join(tmp, "run")
    subprocess.run([mrnav, "run", os.path.join(src, "scenarios", "demo.yaml"), "--duration", "6", "--robots", "3",
                    "--out", run, "--quiet"], check=True)
    subprocess.run([mrnav, "replay", run, "--out", run + "/replay.html"], check=True, stdout=subprocess.DEVNULL)
    log = open(run + "/events.log").read().splitlines()
    walls = sum(1 for l in log if l.startswith("W "))
    obstacles = {}
    for l in log:
        if l.startswith("O "):
            w = l.split()
            obstacles.setdefault(int(w[1]), set()).add(int(w[2]))
    at = max(t for t in obstacles if t <= 4e9)
    b.load("file://%s/replay.html?view=3d&t=4" % run)
    check_no_errors(b, "demo run")
    s = b.js("window.mrnavReplay3d") or {}
    check(s.get("statics") == walls and s.get("robots") == 3 and s.get("obstacles") == len(obstacles[at]),
          "demo run at t = 4 s: %s static boxes (log: %d), %s robots (3), %s obstacles (log: %d)"
          % (s.get("statics"), walls, s.get("robots"), s.get("obstacles"), len(obstacles[at])))
    b.screenshot(os.path.join(tmp, "demo.png"), canvas_rect(b, "#view3d canvas"))
    if os.environ.get("MRNAV_SCREENSHOT_OUT"):
        b.screenshot(os.environ["MRNAV_SCREENSHOT_OUT"])


def main():
    browser, mrnav, src = sys.argv[1:4]
    with tempfile.TemporaryDirectory() as tmp:
        os.makedirs(tmp + "/made_up")
        write_log(tmp + "/made_up/events.log")
        page = tmp + "/made_up.html"
        subprocess.run([mrnav, "replay", tmp + "/made_up", "--out", page], check=True, stdout=subprocess.DEVNULL)
        try:
            with Chromium(browser, 1000, 700) as b:
                check_made_up_run(b, page, tmp)
                check_unknown_kind(b, page, tmp)
                check_real_run(b, mrnav, src, tmp)
        except ProtocolError as e:
            fail("chromium: %s" % e)
    print("%d failure(s)" % failures)
    return min(failures, 100)


if __name__ == "__main__":
    sys.exit(main())

// flexarm 3D view player: plays the arm tracks computed by flexarm.report.view.scene
// with three.js (window.THREE, the vendored bundle) and the arms of arm.js
// (window.FlexarmArm): the scene, controls, text, framing and playback of one view.
// The camera frames every point any frame shows (all arms, tip traces, reference) with a
// margin, from the scene's default direction, and keeps it framed on resize.
// window.flexarmViews holds one controller per mounted view (seek, setScale, tip, ...).
(function () {
  "use strict";
  var T = window.THREE;
  var views = window.flexarmViews = window.flexarmViews || [];
  var FOV = 35;            // vertical field of view [deg]
  var MARGIN_PX = 28;      // free border around the framed arm [CSS px]
  var TRIAD_PX = 96;       // size of the axis triad inset [CSS px]
  var REF_COLOR = 0x30363c;
  var Arm = window.FlexarmArm.Arm, makeTriad = window.FlexarmArm.makeTriad;
  var BODY_COLORS = window.FlexarmArm.BODY_COLORS;

  function el(tag, attrs, parent) {
    var e = document.createElement(tag);
    for (var k in attrs || {}) {
      if (k === "text") e.textContent = attrs[k]; else e.setAttribute(k, attrs[k]);
    }
    if (parent) parent.appendChild(e);
    return e;
  }
  function fmtK(k) { return k >= 100 ? k.toFixed(0) : k >= 10 ? k.toFixed(1) : k.toFixed(2); }
  function niceLength(x) {  // largest 1, 2, 5 x 10^k not above x
    var e = Math.pow(10, Math.floor(Math.log10(x))), best = e;
    [2, 5, 10].forEach(function (m) { if (m * e <= x * (1 + 1e-12)) best = m * e; });
    return best;
  }
  function fmtLength(m) {
    if (m >= 1) return +m.toPrecision(3) + " m";
    if (m >= 0.01) return +(100 * m).toPrecision(3) + " cm";
    return +(1000 * m).toPrecision(3) + " mm";
  }

  function mount(root, data) {
    root.classList.add("flexarm-view");
    var stage = el("div", { "class": "fv-stage" }, root);
    var hud = el("div", { "class": "fv-hud" }, root);
    el("div", { "class": "fv-title", text: data.title || "" }, hud);
    var info = el("div", { "class": "fv-info" }, hud);
    var legend = el("div", { "class": "fv-legend" }, hud);
    var key = el("div", { "class": "fv-key" }, hud);
    var scaleBar = el("div", { "class": "fv-scalebar", title: "length of the bar at the distance of the view centre (the orbit point); the floor grid squares are exact" }, stage);
    var scaleBarLine = el("div", { "class": "fv-scalebar-line" }, scaleBar);
    var scaleBarText = el("div", { "class": "fv-scalebar-text" }, scaleBar);
    var bar = el("div", { "class": "fv-bar" }, root);
    var playBtn = el("button", { type: "button", "class": "fv-play", text: "\u25b6 play" }, bar);
    var timeIn = el("input", { type: "range", "class": "fv-time", "aria-label": "time" }, bar);
    var speedSel = el("select", { "class": "fv-speed", "aria-label": "playback speed", title: "playback speed" }, bar);
    [0.1, 0.25, 0.5, 1, 2, 4].forEach(function (s) {
      var o = el("option", { value: s, text: s + "\u00d7 speed" }, speedSel);
      if (s === 1) o.selected = true;
    });
    var scaleLab = el("label", { "class": "fv-scale-label", title: "magnification of the links' bending (deflection from the rigid arm); 1 = true size" }, bar);
    var scaleIn = el("input", { type: "range", "class": "fv-scale", "aria-label": "deflection magnification" }, scaleLab);
    var scaleTxt = el("span", { "class": "fv-scale-text" }, scaleLab);
    var trueBtn = el("button", { type: "button", "class": "fv-true", title: "switch between the true deflection (\u00d71) and the magnified one" }, bar);
    var resetBtn = el("button", { type: "button", "class": "fv-reset", text: "reset view", title: "frame the whole motion again from the default direction" }, bar);
    var spec = data, ghost = data.arms.length > 1;
    var scene = new T.Scene();
    scene.background = new T.Color(0xf4f6f8);
    scene.add(new T.HemisphereLight(0xffffff, 0x8090a0, 1.6));
    var sun = new T.DirectionalLight(0xffffff, 1.8);
    var up = new T.Vector3().fromArray(spec.view.up);
    var dir0 = new T.Vector3().fromArray(spec.view.direction).normalize();
    sun.position.copy(dir0).multiplyScalar(3).addScaledVector(up, 3);
    scene.add(sun);
    var arms = data.arms.map(function (d, k) { return new Arm(d, spec, k, ghost); });
    arms.forEach(function (arm) { scene.add(arm.group); });
    // reference path of the first arm that has one, and a marker at its current point
    var refArm = arms.filter(function (a) { return a.ref; })[0] || null, refMarker = null;
    if (refArm) {
      var rg = new T.BufferGeometry();
      rg.setAttribute("position", new T.BufferAttribute(refArm.ref.slice(), 3));
      var rl = new T.Line(rg, new T.LineDashedMaterial({ color: REF_COLOR,
        dashSize: 0.015 * spec.radius, gapSize: 0.01 * spec.radius }));
      rl.computeLineDistances();
      rl.userData = { kind: "reference" };
      scene.add(rl);
      refMarker = new T.Mesh(new T.SphereGeometry(spec.tip_size * 0.8, 12, 8),
        new T.MeshBasicMaterial({ color: REF_COLOR, depthTest: false }));
      refMarker.renderOrder = 9;
      refMarker.userData = { kind: "reference-point" };
      scene.add(refMarker);
    }
    var t0 = Math.min.apply(null, arms.map(function (a) { return a.t[0]; }));
    var t1 = Math.max.apply(null, arms.map(function (a) { return a.t[a.F - 1]; }));
    var dtMin = Math.min.apply(null, arms.map(function (a) { return a.F > 1 ? (a.t[a.F - 1] - a.t[0]) / (a.F - 1) : 1; }));
    timeIn.min = t0; timeIn.max = t1; timeIn.step = "any"; timeIn.value = t0;
    var kMax = Math.max(1000, 10 * spec.scale);
    scaleIn.min = 0; scaleIn.max = Math.log10(kMax); scaleIn.step = 0.01;
    // floor grid of round squares in the plane normal to up, at the lowest point
    var R = spec.radius, gs = spec.grid;
    var grid = new T.GridHelper(gs.cell * gs.n, gs.n, 0xb8c2cc, 0xd8dee4);
    grid.quaternion.setFromUnitVectors(new T.Vector3(0, 1, 0), up);
    grid.position.fromArray(gs.origin);
    grid.userData = { kind: "grid", cell: gs.cell };
    scene.add(grid);
    // the fixed base: a pedestal from the floor up to the first joint (the origin) for an
    // arm above its base, a short mount above it for an arm hanging from its base
    var extraPoints = [];  // framed too (the base), widened by the pedestal's radius
    var above = new T.Vector3().fromArray(spec.centre).dot(up) >= 0;
    var lift = above ? Math.min(-new T.Vector3().fromArray(gs.origin).dot(up), 0.3 * spec.reach)
      : 0.12 * spec.reach;
    if (lift > 1e-6) {
      var ped = new T.Mesh(new T.CylinderGeometry(1.3 * spec.joint_size, 1.8 * spec.joint_size, lift, 24),
        new T.MeshStandardMaterial({ color: 0x9aa4ad, metalness: 0.1, roughness: 0.8 }));
      ped.quaternion.setFromUnitVectors(new T.Vector3(0, above ? 1 : -1, 0), up);
      ped.position.copy(up).multiplyScalar(above ? -lift / 2 : lift / 2);
      ped.userData = { kind: "base" };
      scene.add(ped);
      extraPoints.push([0, 0, 0], up.clone().multiplyScalar(above ? -lift : lift).toArray());
    }
    var camera = new T.PerspectiveCamera(FOV, 1.6, R / 200, R * 200);
    camera.up.copy(up);
    camera.position.copy(new T.Vector3().fromArray(spec.centre)).addScaledVector(dir0, 3 * R);
    var triad = makeTriad();
    var renderer = null, controls = null;
    try {
      renderer = new T.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
      renderer.setPixelRatio(window.devicePixelRatio || 1);
      renderer.autoClear = false;
      stage.appendChild(renderer.domElement);
      controls = new T.OrbitControls(camera, renderer.domElement);
      controls.target.fromArray(spec.centre);
      controls.update();
    } catch (err) {
      renderer = null;
      el("div", { "class": "fv-note", text: "This browser offers no WebGL: the 3D view cannot be drawn (" + err.message + ")." }, stage);
    }
    var state = { t: t0, K: spec.scale, speed: 1, playing: false, last: null, auto: true,
      size: null };

    // ---- framing: the camera distance and offset for which every shown point of every
    // frame projects inside the free part of the canvas (a linear condition per point)
    function freeWindow(w, h) {
      var top = Math.min(hud.offsetHeight + 8, 0.45 * h);
      return [-1 + 2 * MARGIN_PX / w, 1 - 2 * MARGIN_PX / w,
        -1 + 2 * MARGIN_PX / h, 1 - 2 * (top + MARGIN_PX / 2) / h];
    }
    function basis(dir) {
      var fwd = dir.clone().normalize().negate();
      var right = new T.Vector3().crossVectors(fwd, up);
      if (right.lengthSq() < 1e-12) right.set(1, 0, 0).addScaledVector(fwd, -fwd.x);
      right.normalize();
      return { fwd: fwd, right: right, upv: new T.Vector3().crossVectors(right, fwd) };
    }
    // camera position and target framing everything seen from direction dir at aspect w/h
    function fit(dir, w, h) {
      var b = basis(dir), win = freeWindow(w, h);
      var ty = Math.tan(FOV * Math.PI / 360), tx = ty * w / h;
      function lin(v, s) {  // v - s fwd, and its length for padding
        var u = v.clone().addScaledVector(b.fwd, -s);
        return [u.x, u.y, u.z, u.length()];
      }
      var ws = [lin(b.right, win[1] * tx), lin(b.right, win[0] * tx),
        lin(b.upv, win[3] * ty), lin(b.upv, win[2] * ty), [b.fwd.x, b.fwd.y, b.fwd.z, 1]];
      var r = ws.map(function () { return [Infinity, -Infinity]; });
      arms.forEach(function (a) { a.extent(state.K, ws, r, spec); });
      extraPoints.forEach(function (p) {
        ws.forEach(function (w, q) {
          var v = w[0] * p[0] + w[1] * p[1] + w[2] * p[2], h = 1.8 * spec.joint_size * w[3];
          r[q][0] = Math.min(r[q][0], v - h); r[q][1] = Math.max(r[q][1], v + h);
        });
      });
      // x <= u1 tx z: max w1.p <= cx + u1 tx s, min w0.p >= cx + u0 tx s (s = -C.fwd)
      var sx = (r[0][1] - r[1][0]) / ((win[1] - win[0]) * tx);
      var sy = (r[2][1] - r[3][0]) / ((win[3] - win[2]) * ty);
      var s = Math.max(sx, sy, -r[4][0] + 0.05 * R);
      var cx = 0.5 * (r[0][1] - win[1] * tx * s + r[1][0] - win[0] * tx * s);
      var cy = 0.5 * (r[2][1] - win[3] * ty * s + r[3][0] - win[2] * ty * s);
      var pos = b.right.clone().multiplyScalar(cx).addScaledVector(b.upv, cy).addScaledVector(b.fwd, -s);
      // orbit point: on the view axis, at the depth of the middle of the framed points
      var depth = 0.5 * (r[4][0] + r[4][1]) + s;
      return { position: pos, target: pos.clone().addScaledVector(b.fwd, depth), distance: depth };
    }
    function stageSize() { return [Math.max(stage.clientWidth, 1), Math.max(stage.clientHeight, 1)]; }
    function frame(dir) {
      var wh = stageSize(), f = fit(dir || dir0, wh[0], wh[1]);
      camera.position.copy(f.position);
      camera.up.copy(up);
      if (controls) { controls.target.copy(f.target); controls.update(); }
      else camera.lookAt(f.target);
    }
    function currentDir() {
      var t = controls ? controls.target : new T.Vector3().fromArray(spec.centre);
      return camera.position.clone().sub(t).normalize();
    }

    var view = {
      root: root, scene: scene, camera: camera, renderer: renderer, controls: controls,
      arms: arms, ready: false,
      time: function () { return state.t; },
      scale: function () { return state.K; },
      speed: function () { return state.speed; },
      playing: function () { return state.playing; },
      seek: function (t) { state.t = Math.min(Math.max(+t, t0), t1); refresh(); return state.t; },
      setScale: function (k) {
        state.K = Math.max(1, +k);
        if (state.auto) frame();
        refresh();
        return state.K;
      },
      setSpeed: function (s) { state.speed = +s; speedSel.value = s; },
      play: function () { state.playing = true; state.last = null; playBtn.textContent = "\u275a\u275a pause"; },
      pause: function () { state.playing = false; playBtn.textContent = "\u25b6 play"; },
      resetView: function () { state.auto = true; frame(); view.render(); },
      tip: function (k) { return arms[k || 0].tipMarker.position.toArray(); },
      status: function (k) { return arms[k || 0].now; },
      times: function (k) { return Array.prototype.slice.call(arms[k || 0].t); },
      meshes: function (kind) {
        var out = [];
        scene.traverse(function (o) { if (o.isMesh && o.userData.kind === kind) out.push(o); });
        return out;
      },
      // pixel position [x, y] (CSS px from the canvas' top left) of a point [m]
      toScreen: function (p) {
        var wh = stageSize(), v = new T.Vector3().fromArray(p).project(camera);
        return [(v.x + 1) / 2 * wh[0], (1 - v.y) / 2 * wh[1], v.z];
      },
      render: function () {
        if (!renderer) return;
        var wh = stageSize();
        renderer.setViewport(0, 0, wh[0], wh[1]);
        renderer.clear();
        renderer.render(scene, camera);
        // axis triad, bottom left
        triad.camera.position.copy(currentDir()).multiplyScalar(3);
        triad.camera.up.copy(camera.up);
        triad.camera.lookAt(0, 0, 0);
        renderer.clearDepth();
        renderer.setScissorTest(true);
        renderer.setScissor(4, 4, TRIAD_PX, TRIAD_PX);
        renderer.setViewport(4, 4, TRIAD_PX, TRIAD_PX);
        renderer.render(triad.scene, triad.camera);
        renderer.setScissorTest(false);
        renderer.setViewport(0, 0, wh[0], wh[1]);
        scaleBarUpdate(wh);
      },
      webgl: renderer !== null,
    };
    function scaleBarUpdate(wh) {
      var d = controls ? camera.position.distanceTo(controls.target) : 3 * R;
      var pxPerM = wh[1] / (2 * d * Math.tan(FOV * Math.PI / 360));
      var L = niceLength(130 / pxPerM);
      scaleBarLine.style.width = (L * pxPerM).toFixed(1) + "px";
      scaleBarText.textContent = fmtLength(L) + " (grid " + fmtLength(gs.cell) + ")";
      view.scaleBar = { metres: L, pixels: L * pxPerM };
    }
    function text() {
      var lines = ["t = " + state.t.toFixed(3) + " s of " + t1.toFixed(2) + " s"];
      arms.forEach(function (a) {
        var n = a.now, s = (ghost ? a.label + ": " : "");
        s += n.error !== null ? "tip error " + (1e3 * n.error).toFixed(2) + " mm, " : "";
        s += "tip deflection " + (1e3 * n.deflection).toFixed(2) + " mm";
        if (a.truncated !== null && state.t >= a.t[a.F - 1]) s += " (log ends in non-finite values at " + a.truncated.toFixed(3) + " s)";
        lines.push(s);
      });
      lines.push(state.K > 1 ? "bending drawn \u00d7" + fmtK(state.K) + ": arm, masses and tip trace show " + fmtK(state.K) +
        " times the deflection from the rigid arm; reference and numbers are true size" : "bending drawn true size (\u00d71)");
      info.textContent = lines.join("\n");
      scaleTxt.textContent = "bending \u00d7" + fmtK(state.K);
      trueBtn.textContent = state.K > 1 ? "true size" : "\u00d7" + fmtK(state.lastK > 1 ? state.lastK : spec.scale);
      trueBtn.style.display = state.K === 1 && !(Math.max(state.lastK || 1, spec.scale) > 1) ? "none" : "";
    }
    function refresh() {
      arms.forEach(function (a) { a.update(state.t, state.K, spec); });
      if (refMarker) {
        var n = refArm.now.reference;
        refMarker.position.set(n[0], n[1], n[2]);
      }
      timeIn.value = state.t;
      scaleIn.value = Math.log10(state.K);
      text();
      view.render();
    }
    // legend: one entry per arm (a checkbox when several), then what the marks mean
    arms.forEach(function (a, k) {
      var item = el("label", { "class": "fv-item" }, legend);
      var box = el("input", { type: "checkbox" }, item);
      box.checked = true;
      el("span", { "class": "fv-swatch", style: "background:#" + a.color.getHexString() }, item);
      el("span", { text: " " + a.label }, item);
      box.addEventListener("change", function () { a.group.visible = box.checked; view.render(); });
      if (arms.length === 1) item.style.display = "none";
    });
    function keyItem(style, label, cls) {
      var s = el("span", { "class": "fv-keyitem" }, key);
      el("span", { "class": cls || "fv-swatch", style: style }, s);
      el("span", { text: label }, s);
      return s;
    }
    keyItem("border-top:2px solid #" + arms[0].color.getHexString(), "tip trace (\u25cf the tip)", "fv-line");
    if (refArm) keyItem("border-top:2px dashed #30363c", "reference path (\u25cf now)", "fv-line");
    var rigidItem = keyItem("border-top:2px dashed #8a949e", "", "fv-line");
    var rigidBox = el("input", { type: "checkbox", "class": "fv-rigid" }, rigidItem);
    rigidBox.checked = true;
    rigidItem.appendChild(document.createTextNode("rigid arm (\u03b4 = 0)"));
    rigidItem.classList.add("fv-toggle");
    rigidBox.addEventListener("change", function () {
      arms.forEach(function (a) { a.rigidLines.forEach(function (l) { l.visible = rigidBox.checked; }); });
      view.render();
    });
    keyItem("background:#9aa4ad", "base");
    var kinds = {};
    spec.bodies.forEach(function (b) { kinds[b.kind] = true; });
    ["hub", "counterweight", "payload"].forEach(function (k) {
      if (kinds[k]) keyItem("background:#" + new T.Color(BODY_COLORS[k]).getHexString() + ";border-radius:50%", k);
    });
    var upName = "up";
    [0, 1, 2].forEach(function (k) {
      if (Math.abs(up.getComponent(k)) > 0.999) upName = (up.getComponent(k) < 0 ? "\u2212" : "") + "xyz"[k] + " up";
    });
    el("div", { "class": "fv-help", text: "drag: rotate \u00b7 wheel: zoom \u00b7 right-drag: pan \u00b7 space: play/pause \u00b7 " + upName + " (against gravity)" }, hud);
    playBtn.addEventListener("click", function () { if (state.playing) view.pause(); else view.play(); });
    resetBtn.addEventListener("click", function () { view.resetView(); });
    trueBtn.addEventListener("click", function () {
      if (state.K > 1) { state.lastK = state.K; view.setScale(1); }
      else view.setScale(state.lastK > 1 ? state.lastK : spec.scale);
    });
    timeIn.addEventListener("input", function () { view.pause(); view.seek(+timeIn.value); });
    speedSel.addEventListener("change", function () { state.speed = +speedSel.value; });
    scaleIn.addEventListener("input", function () { view.setScale(Math.pow(10, +scaleIn.value)); });
    root.tabIndex = 0;
    root.addEventListener("keydown", function (ev) {
      if (ev.code === "Space") { ev.preventDefault(); playBtn.click(); }
    });
    // keep the arm framed: untouched views are framed again, moved ones keep their
    // direction and zoom relative to the frame
    function resize() {
      if (!renderer) return;
      var w = stage.clientWidth, h = stage.clientHeight;
      if (w < 1 || h < 1) return;
      var old = state.size;
      renderer.setSize(w, h, false);
      camera.aspect = w / h;
      camera.updateProjectionMatrix();
      if (state.auto || !old) frame();
      else if (old[0] !== w || old[1] !== h) {
        var dir = currentDir();
        var a = fit(dir, old[0], old[1]).distance, b = fit(dir, w, h).distance;
        camera.position.sub(controls.target).multiplyScalar(b / a).add(controls.target);
        controls.update();
      }
      state.size = [w, h];
      view.render();
    }
    if (window.ResizeObserver) new ResizeObserver(resize).observe(stage);
    window.addEventListener("resize", resize);
    if (controls) {
      controls.addEventListener("change", view.render);
      controls.addEventListener("start", function () { state.auto = false; });
    }
    function loop(now) {
      if (state.playing) {
        if (state.last !== null) {
          var t = state.t + state.speed * (now - state.last) / 1000;
          if (t > t1) t = t0 + (t - t1) % Math.max(t1 - t0, dtMin);
          view.seek(t);
        }
        state.last = now;
      }
      requestAnimationFrame(loop);
    }
    // deep link: view.html#t=3.2&k=10 opens at that time and magnification
    var hsh = {};
    (location.hash || "").replace(/^#/, "").split("&").forEach(function (kv) {
      var p = kv.split("="); if (p.length === 2) hsh[p[0]] = parseFloat(p[1]);
    });
    if (isFinite(hsh.k)) state.K = Math.max(1, hsh.k);
    if (isFinite(hsh.t)) state.t = Math.min(Math.max(hsh.t, t0), t1);
    refresh();
    resize();
    requestAnimationFrame(loop);
    view.ready = true;
    views.push(view);
    root.setAttribute("data-ready", "1");
    return view;
  }

  window.FlexarmView = { mount: mount, three: T.REVISION };
})();

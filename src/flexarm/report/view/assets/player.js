// flexarm 3D view player: plays the arm tracks computed by flexarm.report.view.scene
// with three.js (window.THREE, the vendored bundle). Shown position of every point:
// p + (K - 1) d, p the simulated point, d its displacement from the rigid arm, K the
// deflection magnification; between two frames, linear interpolation in time.
// window.flexarmViews holds one controller per mounted view (seek, setScale, tip, ...).
(function () {
  "use strict";
  var T = window.THREE;
  var views = window.flexarmViews = window.flexarmViews || [];

  function bytes(s) {
    var bin = atob(s), u = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) u[i] = bin.charCodeAt(i);
    return u.buffer;
  }
  function f32(s) { return s == null ? null : new Float32Array(bytes(s)); }
  function f64(s) { return new Float64Array(bytes(s)); }
  function el(tag, attrs, parent) {
    var e = document.createElement(tag);
    for (var k in attrs || {}) {
      if (k === "text") e.textContent = attrs[k]; else e.setAttribute(k, attrs[k]);
    }
    if (parent) parent.appendChild(e);
    return e;
  }
  function fmtK(k) { return k >= 100 ? k.toFixed(0) : k >= 10 ? k.toFixed(1) : k.toFixed(2); }

  // one arm: its arrays and the three.js objects that show it
  function Arm(data, spec, index, ghost) {
    this.label = data.label;
    this.t = f64(data.t);
    this.F = this.t.length;
    this.links = f32(data.links); this.links_d = f32(data.links_d);
    this.e2 = f32(data.link_e2);
    this.joints = f32(data.joints); this.joints_d = f32(data.joints_d);
    this.axis = f32(data.joint_axis);
    this.bodies = f32(data.bodies); this.bodies_d = f32(data.bodies_d);
    this.tipP = f32(data.tip); this.tip_d = f32(data.tip_d);
    this.ref = f32(data.reference);
    this.truncated = data.truncated_at;
    this.color = new T.Color(data.color);
    this.group = new T.Group();
    this.group.name = "arm " + index;
    var nL = spec.n_links, P = spec.n_points, self = this;
    var opacity = ghost ? 0.55 : 1.0;
    function mat(color) {
      return new T.MeshStandardMaterial({ color: color, metalness: 0.2, roughness: 0.55,
        flatShading: true, transparent: ghost, opacity: opacity, depthWrite: !ghost });
    }
    this.linkMeshes = [];
    for (var l = 0; l < nL; l++) {
      var g = new T.BufferGeometry();
      g.setAttribute("position", new T.BufferAttribute(new Float32Array(P * 4 * 3), 3));
      var idx = [];
      for (var j = 0; j < P - 1; j++) {
        for (var c = 0; c < 4; c++) {
          var a = 4 * j + c, b = 4 * j + (c + 1) % 4, a2 = a + 4, b2 = b + 4;
          idx.push(a, b, b2, a, b2, a2);
        }
      }
      idx.push(0, 2, 1, 0, 3, 2);
      var e = 4 * (P - 1); idx.push(e, e + 1, e + 2, e, e + 2, e + 3);
      g.setIndex(idx);
      var m = new T.Mesh(g, mat(this.color));
      m.frustumCulled = false;
      m.name = "link " + (l + 1);
      m.userData = { kind: "link", arm: index, link: l };
      this.group.add(m);
      this.linkMeshes.push(m);
    }
    var js = spec.joint_size;
    this.jointMeshes = [];
    for (var i = 0; i < spec.n_joints; i++) {
      var jm = new T.Mesh(new T.CylinderGeometry(js, js, 2.2 * js, 24), mat(0x5b6770));
      jm.userData = { kind: "joint", arm: index, joint: i };
      jm.name = "joint " + (i + 1);
      this.group.add(jm);
      this.jointMeshes.push(jm);
    }
    var colors = { hub: 0x39424a, counterweight: 0x8a6d3b, payload: 0xd98c1f };
    this.bodyMeshes = spec.bodies.map(function (b, k) {
      var bm = new T.Mesh(new T.SphereGeometry(b.radius, 24, 16), mat(colors[b.kind]));
      bm.userData = { kind: b.kind, arm: index, body: k };
      bm.name = b.kind + " " + (b.joint + 1);
      self.group.add(bm);
      return bm;
    });
    this.tipMarker = new T.Mesh(new T.SphereGeometry(spec.tip_size, 16, 12),
      new T.MeshBasicMaterial({ color: 0xd62728 }));
    this.tipMarker.userData = { kind: "tip", arm: index };
    this.tipMarker.name = "tip";
    this.group.add(this.tipMarker);
    var tg = new T.BufferGeometry();
    tg.setAttribute("position", new T.BufferAttribute(new Float32Array(this.F * 3), 3));
    this.trace = new T.Line(tg, new T.LineBasicMaterial({ color: this.color }));
    this.trace.frustumCulled = false;
    this.trace.userData = { kind: "trace", arm: index };
    this.group.add(this.trace);
    this.traceScale = null;
  }

  // frame i and weight a for time t (clamped to the arm's own time span)
  Arm.prototype.locate = function (t) {
    var ts = this.t, n = this.F;
    if (n === 1 || t <= ts[0]) return [0, 0];
    if (t >= ts[n - 1]) return [n - 1, 0];
    var lo = 0, hi = n - 1;
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (ts[mid] <= t) lo = mid; else hi = mid; }
    return [lo, (t - ts[lo]) / (ts[hi] - ts[lo])];
  };
  // interpolated value of component o (within a frame of size s) of array arr
  function at(arr, s, o, i, a) {
    var v = arr[i * s + o];
    return a > 0 ? v + a * (arr[(i + 1) * s + o] - v) : v;
  }
  function shown(p, d, s, o, i, a, K) { return at(p, s, o, i, a) + (K - 1) * at(d, s, o, i, a); }

  Arm.prototype.update = function (t, K, spec) {
    var loc = this.locate(t), i = loc[0], a = loc[1];
    var nL = spec.n_links, P = spec.n_points, fs = nL * P * 3, k, c;
    var pts = new Array(P);
    for (var l = 0; l < nL; l++) {
      for (var j = 0; j < P; j++) {
        var o = (l * P + j) * 3;
        pts[j] = new T.Vector3(shown(this.links, this.links_d, fs, o, i, a, K),
          shown(this.links, this.links_d, fs, o + 1, i, a, K),
          shown(this.links, this.links_d, fs, o + 2, i, a, K));
      }
      var e2 = new T.Vector3(at(this.e2, nL * 3, l * 3, i, a), at(this.e2, nL * 3, l * 3 + 1, i, a),
        at(this.e2, nL * 3, l * 3 + 2, i, a));
      var hs = spec.sections[l], pos = this.linkMeshes[l].geometry.attributes.position;
      for (j = 0; j < P; j++) {
        var tan = pts[Math.min(j + 1, P - 1)].clone().sub(pts[Math.max(j - 1, 0)]).normalize();
        var u = e2.clone().addScaledVector(tan, -e2.dot(tan)).normalize();
        var v = new T.Vector3().crossVectors(tan, u);
        var corners = [[1, 1], [-1, 1], [-1, -1], [1, -1]];
        for (c = 0; c < 4; c++) {
          var q = pts[j].clone().addScaledVector(u, 0.5 * hs[0] * corners[c][0])
            .addScaledVector(v, 0.5 * hs[1] * corners[c][1]);
          pos.setXYZ(4 * j + c, q.x, q.y, q.z);
        }
      }
      pos.needsUpdate = true;
    }
    var N = spec.n_joints, up = new T.Vector3(0, 1, 0);
    for (k = 0; k < N; k++) {
      var jm = this.jointMeshes[k];
      jm.position.set(shown(this.joints, this.joints_d, N * 3, 3 * k, i, a, K),
        shown(this.joints, this.joints_d, N * 3, 3 * k + 1, i, a, K),
        shown(this.joints, this.joints_d, N * 3, 3 * k + 2, i, a, K));
      var ax = new T.Vector3(at(this.axis, N * 3, 3 * k, i, a), at(this.axis, N * 3, 3 * k + 1, i, a),
        at(this.axis, N * 3, 3 * k + 2, i, a)).normalize();
      jm.quaternion.setFromUnitVectors(up, ax);
    }
    var B = this.bodyMeshes.length;
    for (k = 0; k < B; k++) {
      this.bodyMeshes[k].position.set(shown(this.bodies, this.bodies_d, B * 3, 3 * k, i, a, K),
        shown(this.bodies, this.bodies_d, B * 3, 3 * k + 1, i, a, K),
        shown(this.bodies, this.bodies_d, B * 3, 3 * k + 2, i, a, K));
    }
    this.tipMarker.position.set(shown(this.tipP, this.tip_d, 3, 0, i, a, K),
      shown(this.tipP, this.tip_d, 3, 1, i, a, K), shown(this.tipP, this.tip_d, 3, 2, i, a, K));
    if (this.traceScale !== K) {
      var tp = this.trace.geometry.attributes.position;
      for (k = 0; k < this.F; k++) {
        tp.setXYZ(k, shown(this.tipP, this.tip_d, 3, 0, k, 0, K),
          shown(this.tipP, this.tip_d, 3, 1, k, 0, K), shown(this.tipP, this.tip_d, 3, 2, k, 0, K));
      }
      tp.needsUpdate = true;
      this.traceScale = K;
    }
    this.trace.geometry.setDrawRange(0, i + 1);
    // true (unmagnified) tip, reference and deflection at t
    var tip = [0, 1, 2].map(function (c) { return at(this.tipP, 3, c, i, a); }, this);
    var dfl = [0, 1, 2].map(function (c) { return at(this.tip_d, 3, c, i, a); }, this);
    var ref = this.ref ? [0, 1, 2].map(function (c) { return at(this.ref, 3, c, i, a); }, this) : null;
    this.now = { tip: tip, deflection: Math.hypot.apply(null, dfl), reference: ref,
      error: ref ? Math.hypot(tip[0] - ref[0], tip[1] - ref[1], tip[2] - ref[2]) : null };
  };

  function mount(root, data) {
    root.classList.add("flexarm-view");
    var stage = el("div", { "class": "fv-stage" }, root);
    var hud = el("div", { "class": "fv-hud" }, root);
    var title = el("div", { "class": "fv-title", text: data.title || "" }, hud);
    var info = el("div", { "class": "fv-info" }, hud);
    var legend = el("div", { "class": "fv-legend" }, hud);
    var bar = el("div", { "class": "fv-bar" }, root);
    var playBtn = el("button", { type: "button", "class": "fv-play", text: "\u25b6 play" }, bar);
    var timeIn = el("input", { type: "range", "class": "fv-time", "aria-label": "time" }, bar);
    var speedSel = el("select", { "class": "fv-speed", "aria-label": "playback speed" }, bar);
    [0.1, 0.25, 0.5, 1, 2, 4].forEach(function (s) {
      var o = el("option", { value: s, text: s + "\u00d7" }, speedSel);
      if (s === 1) o.selected = true;
    });
    var scaleLab = el("label", { "class": "fv-scale-label" }, bar);
    var scaleIn = el("input", { type: "range", "class": "fv-scale", "aria-label": "deflection magnification" }, scaleLab);
    var scaleTxt = el("span", { "class": "fv-scale-text" }, scaleLab);
    var spec = data, ghost = data.arms.length > 1;
    var scene = new T.Scene();
    scene.background = new T.Color(0xf4f6f8);
    scene.add(new T.HemisphereLight(0xffffff, 0x8090a0, 1.6));
    var sun = new T.DirectionalLight(0xffffff, 1.8);
    sun.position.set(2, -3, 4);
    scene.add(sun);
    var arms = data.arms.map(function (d, k) { return new Arm(d, spec, k, ghost); });
    arms.forEach(function (arm) { scene.add(arm.group); });
    // reference path of the first arm that has one, and a marker at its current point
    var refArm = arms.filter(function (a) { return a.ref; })[0] || null, refMarker = null;
    if (refArm) {
      var rg = new T.BufferGeometry();
      rg.setAttribute("position", new T.BufferAttribute(refArm.ref.slice(), 3));
      var rl = new T.Line(rg, new T.LineBasicMaterial({ color: 0x2ca02c }));
      rl.userData = { kind: "reference" };
      scene.add(rl);
      refMarker = new T.Mesh(new T.SphereGeometry(spec.tip_size * 0.8, 12, 8),
        new T.MeshBasicMaterial({ color: 0x2ca02c }));
      refMarker.userData = { kind: "reference-point" };
      scene.add(refMarker);
    }
    var t0 = Math.min.apply(null, arms.map(function (a) { return a.t[0]; }));
    var t1 = Math.max.apply(null, arms.map(function (a) { return a.t[a.F - 1]; }));
    var dtMin = Math.min.apply(null, arms.map(function (a) { return a.F > 1 ? (a.t[a.F - 1] - a.t[0]) / (a.F - 1) : 1; }));
    timeIn.min = t0; timeIn.max = t1; timeIn.step = "any"; timeIn.value = t0;
    var kMax = Math.max(1000, 10 * spec.scale);
    scaleIn.min = 0; scaleIn.max = Math.log10(kMax); scaleIn.step = 0.01;
    // ground grid in the base xy-plane, camera aimed at the arm's space
    var c = spec.centre, R = spec.radius;
    var grid = new T.GridHelper(4 * R, 20, 0xb8c2cc, 0xd8dee4);
    grid.rotation.x = Math.PI / 2;
    grid.position.set(c[0], c[1], spec.floor);
    scene.add(grid);
    var camera = new T.PerspectiveCamera(40, 1.6, R / 100, R * 100);
    camera.up.set(0, 0, 1);
    var dir = new T.Vector3(0.9, -1.6, 0.7).normalize();
    camera.position.set(c[0], c[1], c[2]).addScaledVector(dir, 2.4 * R);
    var renderer = null, controls = null, note = null;
    try {
      renderer = new T.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
      renderer.setPixelRatio(window.devicePixelRatio || 1);
      stage.appendChild(renderer.domElement);
      controls = new T.OrbitControls(camera, renderer.domElement);
      controls.target.set(c[0], c[1], c[2]);
      controls.update();
    } catch (err) {
      renderer = null;
      note = el("div", { "class": "fv-note", text: "This browser offers no WebGL: the 3D view cannot be drawn (" + err.message + ")." }, stage);
    }
    var state = { t: t0, K: spec.scale, speed: 1, playing: false, last: null };
    var view = {
      root: root, scene: scene, camera: camera, renderer: renderer, controls: controls,
      arms: arms, ready: false,
      time: function () { return state.t; },
      scale: function () { return state.K; },
      seek: function (t) { state.t = Math.min(Math.max(+t, t0), t1); refresh(); return state.t; },
      setScale: function (k) { state.K = Math.max(1, +k); refresh(); return state.K; },
      setSpeed: function (s) { state.speed = +s; speedSel.value = s; },
      play: function () { state.playing = true; state.last = null; playBtn.textContent = "\u275a\u275a pause"; },
      pause: function () { state.playing = false; playBtn.textContent = "\u25b6 play"; },
      tip: function (k) { return arms[k || 0].tipMarker.position.toArray(); },
      status: function (k) { return arms[k || 0].now; },
      times: function (k) { return Array.prototype.slice.call(arms[k || 0].t); },
      meshes: function (kind) {
        var out = [];
        scene.traverse(function (o) { if (o.isMesh && o.userData.kind === kind) out.push(o); });
        return out;
      },
      render: function () { if (renderer) renderer.render(scene, camera); },
      webgl: renderer !== null,
    };
    function text() {
      var lines = ["t = " + state.t.toFixed(3) + " s of " + t1.toFixed(2) + " s"];
      arms.forEach(function (a) {
        var n = a.now, s = (ghost ? a.label + ": " : "");
        s += n.error !== null ? "tip error " + (1e3 * n.error).toFixed(2) + " mm, " : "";
        s += "tip deflection " + (1e3 * n.deflection).toFixed(2) + " mm";
        if (a.truncated !== null && state.t >= a.t[a.F - 1]) s += " (log ends in non-finite values at " + a.truncated.toFixed(3) + " s)";
        lines.push(s);
      });
      info.textContent = lines.join("\n");
      scaleTxt.textContent = "deflection \u00d7" + fmtK(state.K);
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
    arms.forEach(function (a, k) {
      var item = el("label", { "class": "fv-item" }, legend);
      var box = el("input", { type: "checkbox" }, item);
      box.checked = true;
      el("span", { "class": "fv-swatch", style: "background:" + "#" + a.color.getHexString() }, item);
      el("span", { text: " " + a.label }, item);
      box.addEventListener("change", function () { a.group.visible = box.checked; view.render(); });
      if (arms.length === 1) item.style.display = "none";
    });
    el("div", { "class": "fv-help", text: "drag: rotate \u00b7 wheel: zoom \u00b7 right-drag: pan \u00b7 space: play/pause. Deflection from the rigid arm magnified; tip error and deflection true." }, hud);
    playBtn.addEventListener("click", function () { if (state.playing) view.pause(); else view.play(); });
    timeIn.addEventListener("input", function () { view.pause(); view.seek(+timeIn.value); });
    speedSel.addEventListener("change", function () { state.speed = +speedSel.value; });
    scaleIn.addEventListener("input", function () { view.setScale(Math.pow(10, +scaleIn.value)); });
    root.tabIndex = 0;
    root.addEventListener("keydown", function (ev) {
      if (ev.code === "Space") { ev.preventDefault(); playBtn.click(); }
    });
    function resize() {
      if (!renderer) return;
      var w = stage.clientWidth, h = stage.clientHeight;
      if (w < 1 || h < 1) return;
      renderer.setSize(w, h);
      camera.aspect = w / h;
      camera.updateProjectionMatrix();
      view.render();
    }
    if (window.ResizeObserver) new ResizeObserver(resize).observe(stage);
    window.addEventListener("resize", resize);
    if (controls) controls.addEventListener("change", view.render);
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
    var h = {};
    (location.hash || "").replace(/^#/, "").split("&").forEach(function (kv) {
      var p = kv.split("="); if (p.length === 2) h[p[0]] = parseFloat(p[1]);
    });
    if (isFinite(h.k)) state.K = Math.max(1, h.k);
    if (isFinite(h.t)) state.t = Math.min(Math.max(h.t, t0), t1);
    resize();
    refresh();
    requestAnimationFrame(loop);
    view.ready = true;
    views.push(view);
    root.setAttribute("data-ready", "1");
    return view;
  }

  window.FlexarmView = { mount: mount, three: T.REVISION };
})();

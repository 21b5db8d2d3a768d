// flexarm 3D view: one arm of a scene (its arrays and the three.js objects that show it)
// and the axis triad, for player.js. Shown position of every point: p + (K - 1) d, p the
// simulated point, d its displacement from the rigid arm, K the deflection magnification;
// between two frames, linear interpolation in time. Defines window.FlexarmArm.
(function () {
  "use strict";
  var T = window.THREE;
  var RIGID_COLOR = 0x8a949e;

  function bytes(s) {
    var bin = atob(s), u = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) u[i] = bin.charCodeAt(i);
    return u.buffer;
  }
  function f32(s) { return s == null ? null : new Float32Array(bytes(s)); }
  function f64(s) { return new Float64Array(bytes(s)); }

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
    this.rigidLines = [];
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
      // the rigid arm (delta = 0) at the same joint angles: a thin dashed line
      var rg = new T.BufferGeometry();
      rg.setAttribute("position", new T.BufferAttribute(new Float32Array(P * 3), 3));
      var rl = new T.Line(rg, new T.LineDashedMaterial({ color: RIGID_COLOR,
        dashSize: 0.012 * spec.radius, gapSize: 0.008 * spec.radius }));
      rl.frustumCulled = false;
      rl.renderOrder = 2;
      rl.userData = { kind: "rigid", arm: index, link: l };
      this.group.add(rl);
      this.rigidLines.push(rl);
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
    this.bodyMeshes = spec.bodies.map(function (b, k) {
      var bm = new T.Mesh(new T.SphereGeometry(b.radius, 24, 16), mat(BODY_COLORS[b.kind]));
      bm.userData = { kind: b.kind, arm: index, body: k };
      bm.name = b.kind + " " + (b.joint + 1);
      self.group.add(bm);
      return bm;
    });
    // the tip: a dot in the arm's colour drawn over everything (it sits inside a payload)
    this.tipMarker = new T.Mesh(new T.SphereGeometry(spec.tip_size, 16, 12),
      new T.MeshBasicMaterial({ color: this.color.clone().multiplyScalar(0.7), depthTest: false }));
    this.tipMarker.renderOrder = 10;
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
  var BODY_COLORS = { hub: 0x39424a, counterweight: 0x8a6d3b, payload: 0xd98c1f };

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

  // [min, max] of w . (shown point) over every frame of this arm at magnification K, each
  // point widened by its body's size; ranges r (array of [min, max]) for directions ws
  Arm.prototype.extent = function (K, ws, r, spec) {
    var self = this;
    function scan(p, d, n, pad) {
      for (var k = 0; k < n; k += 3) {
        var x = p[k] + (K - 1) * d[k], y = p[k + 1] + (K - 1) * d[k + 1],
          z = p[k + 2] + (K - 1) * d[k + 2];
        for (var q = 0; q < ws.length; q++) {
          var w = ws[q], v = w[0] * x + w[1] * y + w[2] * z, h = pad(k) * w[3];
          if (v - h < r[q][0]) r[q][0] = v - h;
          if (v + h > r[q][1]) r[q][1] = v + h;
        }
      }
    }
    var half = Math.max.apply(null, spec.sections.map(function (s) { return Math.max(s[0], s[1]); })) / 2;
    scan(this.links, this.links_d, this.links.length, function () { return half; });
    scan(this.joints, this.joints_d, this.joints.length, function () { return 1.5 * spec.joint_size; });
    var B = spec.bodies.length;
    if (B) scan(this.bodies, this.bodies_d, this.bodies.length, function (k) { return spec.bodies[(k / 3) % B].radius; });
    scan(this.tipP, this.tip_d, this.tipP.length, function () { return spec.tip_size; });
    if (this.ref) scan(this.ref, new Float32Array(this.ref.length), this.ref.length, function () { return 0; });
    void self;
  };

  Arm.prototype.update = function (t, K, spec) {
    var loc = this.locate(t), i = loc[0], a = loc[1];
    var nL = spec.n_links, P = spec.n_points, fs = nL * P * 3, k, c;
    var pts = new Array(P);
    for (var l = 0; l < nL; l++) {
      var rp = this.rigidLines[l].geometry.attributes.position;
      for (var j = 0; j < P; j++) {
        var o = (l * P + j) * 3;
        pts[j] = new T.Vector3(shown(this.links, this.links_d, fs, o, i, a, K),
          shown(this.links, this.links_d, fs, o + 1, i, a, K),
          shown(this.links, this.links_d, fs, o + 2, i, a, K));
        rp.setXYZ(j, shown(this.links, this.links_d, fs, o, i, a, 0),
          shown(this.links, this.links_d, fs, o + 1, i, a, 0),
          shown(this.links, this.links_d, fs, o + 2, i, a, 0));
      }
      rp.needsUpdate = true;
      this.rigidLines[l].computeLineDistances();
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

  // x, y, z arrows with their letters, drawn in a corner with the main camera's rotation
  function makeTriad() {
    var scene = new T.Scene(), colors = [0xd62728, 0x2ca02c, 0x1f77b4], names = ["x", "y", "z"];
    var yAxis = new T.Vector3(0, 1, 0);
    for (var k = 0; k < 3; k++) {
      var d = new T.Vector3(); d.setComponent(k, 1);
      var m = new T.MeshBasicMaterial({ color: colors[k] });
      var shaft = new T.Mesh(new T.CylinderGeometry(0.045, 0.045, 0.72, 12), m);
      shaft.position.copy(d).multiplyScalar(0.36);
      shaft.quaternion.setFromUnitVectors(yAxis, d);
      var head = new T.Mesh(new T.CylinderGeometry(0, 0.12, 0.28, 16), m);
      head.position.copy(d).multiplyScalar(0.86);
      head.quaternion.setFromUnitVectors(yAxis, d);
      scene.add(shaft, head);
      var cv = document.createElement("canvas"); cv.width = cv.height = 64;
      var g = cv.getContext("2d");
      g.font = "bold 52px system-ui, sans-serif"; g.textAlign = "center"; g.textBaseline = "middle";
      g.fillStyle = "#" + new T.Color(colors[k]).getHexString(); g.fillText(names[k], 32, 34);
      var tex = new T.CanvasTexture(cv);
      tex.colorSpace = "srgb";
      var sp = new T.Sprite(new T.SpriteMaterial({ map: tex, depthTest: false }));
      sp.position.copy(d).multiplyScalar(1.25); sp.scale.set(0.5, 0.5, 1);
      sp.userData = { kind: "axis-label", axis: names[k] };
      scene.add(sp);
    }
    var cam = new T.OrthographicCamera(-1.5, 1.5, 1.5, -1.5, 0.1, 10);
    return { scene: scene, camera: cam };
  }

  window.FlexarmArm = { Arm: Arm, makeTriad: makeTriad, BODY_COLORS: BODY_COLORS };
})();

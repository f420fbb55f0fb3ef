// The replay player: every panel plays its run in real time (frame k at k dt seconds of wall
// time), with its own frame counter and scrubber; the cloth is drawn as shaded faces and the
// chain as lines, in one perspective view per scene; pinned particles as black squares.
(function () {
  var data = JSON.parse(document.getElementById('replay-data').textContent);
  var dtMs = 1000 * data.dt;
  var colors = [[31, 119, 180], [214, 39, 40]];
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function unit(a) { var n = Math.sqrt(dot(a, a)) || 1; return [a[0] / n, a[1] / n, a[2] / n]; }
  // A camera looking at the bounding box of the scene's first (stable) run, from the front,
  // above and to the side.
  function camera(scene) {
    var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    scene.runs[0].frames.forEach(function (x) {
      for (var i = 0; i < x.length; i++) { lo[i % 3] = Math.min(lo[i % 3], x[i]); hi[i % 3] = Math.max(hi[i % 3], x[i]); }
    });
    var c = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
    var r = Math.max(1e-3, Math.sqrt(dot(sub(hi, lo), sub(hi, lo))) / 2), d = 2.5 * r;
    var az = 0.6, el = 0.35;
    var eye = [c[0] + d * Math.cos(el) * Math.sin(az), c[1] + d * Math.sin(el), c[2] + d * Math.cos(el) * Math.cos(az)];
    var f = unit(sub(c, eye)), right = unit(cross(f, [0, 1, 0])), up = cross(right, f);
    return { eye: eye, f: f, right: right, up: up, d: d, r: r, light: unit([0.3, 1, 0.6]) };
  }
  function project(cam, c, p) {
    var q = sub(p, cam.eye), z = dot(q, cam.f);
    if (!(z > 0.2 * cam.d)) return null;
    var scale = 0.42 * Math.min(c.width, c.height) * cam.d / cam.r / z;
    var x = c.width / 2 + scale * dot(q, cam.right), y = c.height / 2 - scale * dot(q, cam.up);
    if (!isFinite(x) || !isFinite(y)) return null;
    var m = 3 * Math.max(c.width, c.height);
    return [Math.max(-m, Math.min(m, x)), Math.max(-m, Math.min(m, y)), z];
  }
  function draw(p) {
    var s = p.scene, run = p.run, c = p.canvas, g = c.getContext('2d');
    var k = Math.min(p.frame, run.frames.length - 1), x = run.frames[k], cam = p.cam;
    var pt = function (i) { return [x[3 * i], x[3 * i + 1], x[3 * i + 2]]; };
    var screen = [];
    for (var i = 0; i < x.length / 3; i++) screen.push(project(cam, c, pt(i)));
    g.clearRect(0, 0, c.width, c.height);
    var rgb = colors[+c.dataset.run];
    if (s.faces.length) {
      var faces = s.faces.filter(function (q) { return q.every(function (i) { return screen[i]; }); });
      faces.sort(function (a, b) {
        return b.reduce(function (t, i) { return t + screen[i][2]; }, 0) - a.reduce(function (t, i) { return t + screen[i][2]; }, 0);
      });
      faces.forEach(function (q) {
        var n = unit(cross(sub(pt(q[2]), pt(q[0])), sub(pt(q[3]), pt(q[1]))));
        var shade = 0.45 + 0.55 * Math.abs(dot(n, cam.light));
        var fill = 'rgb(' + rgb.map(function (v) { return Math.round(v * shade + 40 * (1 - shade)); }).join(',') + ')';
        g.fillStyle = fill; g.strokeStyle = fill; g.lineWidth = 0.6;
        g.beginPath();
        g.moveTo(screen[q[0]][0], screen[q[0]][1]);
        for (var j = 1; j < 4; j++) g.lineTo(screen[q[j]][0], screen[q[j]][1]);
        g.closePath(); g.fill(); g.stroke();
      });
    } else {
      g.strokeStyle = 'rgb(' + rgb.join(',') + ')'; g.lineWidth = 2;
      g.beginPath();
      s.springs.forEach(function (e) {
        var a = screen[e[0]], b = screen[e[1]];
        if (a && b) { g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); }
      });
      g.stroke();
    }
    g.fillStyle = '#000';
    s.pinned.forEach(function (i) { var a = screen[i]; if (a) g.fillRect(a[0] - 4, a[1] - 4, 8, 8); });
    var status = 't = ' + (p.frame * data.dt).toFixed(3) + ' s';
    if (run.diverged_step !== null && p.frame >= run.diverged_step) status += ', diverged at step ' + run.diverged_step;
    if (p.frame > k) status += ', stopped: non-finite';
    g.font = '13px sans-serif';
    g.fillText(status, 8, 16);
    p.slider.value = String(p.frame);
    p.counter.textContent = 'frame ' + p.frame + ' / ' + (s.frames_total - 1);
    p.el.setAttribute('data-frame', String(p.frame));
  }
  var panels = [];
  document.querySelectorAll('figure.replay-panel').forEach(function (el) {
    var c = el.querySelector('canvas'), s = data.scenes[+c.dataset.scene];
    var p = { el: el, canvas: c, scene: s, run: s.runs[+c.dataset.run], frame: 0, held: false,
      slider: el.querySelector('input[type=range]'), counter: el.querySelector('.frame') };
    p.cam = camera(s);
    // Dragging a scrubber holds its panel at that frame until play is pressed.
    p.slider.addEventListener('input', function () { p.frame = +p.slider.value; p.held = true; draw(p); });
    panels.push(p);
  });
  var playing = true, last = performance.now(), owed = 0, advanced = 0, playedMs = 0;
  var button = document.getElementById('replay-toggle');
  button.addEventListener('click', function () {
    playing = !playing;
    if (playing) panels.forEach(function (p) { p.held = false; });
    this.textContent = playing ? 'pause' : 'play';
  });
  // Real time: the frames owed since the last tick, whatever the timer's jitter.
  function tick() {
    var now = performance.now();
    if (playing) {
      playedMs += now - last;
      owed += now - last;
      var steps = Math.floor(owed / dtMs);
      if (steps > 0) {
        owed -= steps * dtMs;
        advanced += steps;
        panels.forEach(function (p) { if (!p.held) { p.frame = (p.frame + steps) % p.scene.frames_total; draw(p); } });
      }
    }
    last = now;
    document.getElementById('replay-frame').textContent = String(advanced);
    document.body.setAttribute('data-replay-frame', String(advanced));
    document.body.setAttribute('data-replay-played-ms', String(Math.round(playedMs)));
    document.body.setAttribute('data-replay-fps', String(1 / data.dt));
  }
  panels.forEach(draw);
  setInterval(tick, 4);
  // `#replay-scrub-test` (the browser check): move the first panel's scrubber to frame 25
  // as a user would, through its input event.
  if (location.hash === '#replay-scrub-test' && panels.length) {
    setTimeout(function () {
      var s = panels[0].slider;
      s.value = '25';
      s.dispatchEvent(new Event('input'));
    }, 500);
  }
})();

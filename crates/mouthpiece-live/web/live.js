// The OBS page: draws the character and follows the /ws event stream (schema v1).
"use strict";

(async function () {
  const params = new URLSearchParams(location.search);
  // The server's access token, passed on exactly as it is in this page's URL (URLSearchParams
  // would turn a "+" into a space) to the requests that need it.
  const token = (location.search.match(/[?&]token=([^&#]*)/) || [])[1];
  const auth = token ? `?token=${token}` : "";
  const config = await fetch(`/api/config${auth}`).then((r) => r.json()).catch(() => ({}));
  const size = parseInt(params.get("size") || "360", 10);
  const character = params.get("character") || (config.mouths ? "images" : "pip");
  const bg = params.get("bg");
  if (bg) document.body.style.background = /^[0-9a-f]{3,8}$/i.test(bg) ? `#${bg}` : bg;
  const stage = document.getElementById("stage");
  const opts = { character, size, mouths: config.mouths };

  if (params.get("sheet")) return sheet(opts);
  const ch = Mouthpiece.createCharacter(stage, opts);
  const label = document.createElement("div");
  label.className = "mp-name";
  if (params.get("names")) stage.appendChild(label);
  const showName = (v) => (label.textContent = v === "rest" ? "" : v);
  const pose = params.get("pose");
  if (pose) {
    pose === "rest" ? ch.rest() : ch.set(pose);
    return showName(ch.shown());
  }

  // In the server's test/debug mode the page reports what it displayed for each frame.
  const report = config.report ? [] : null;
  let finished = false;

  function connect() {
    const url = params.get("ws") || `ws://${location.host}/ws${auth}`;
    const ws = new WebSocket(url);
    ws.onmessage = (m) => {
      const msg = JSON.parse(m.data);
      if (msg.v !== 1) return;
      if (msg.type === "viseme") {
        ch.set(msg.viseme);
        const shown = ch.shown();
        showName(shown);
        if (report) report.push({ frame: msg.frame, viseme: shown });
      } else if (msg.type === "end") {
        ch.rest();
        showName("rest");
        if (report) {
          finished = true;
          ws.send(JSON.stringify({ type: "report", displayed: report }));
          ws.close();
        }
      }
    };
    // A restarted server (or the end of a file) is not the end of the page: keep trying.
    ws.onclose = () => {
      ch.rest();
      if (!finished) setTimeout(connect, 1000);
    };
  }
  connect();

  function sheet(opts) {
    const box = document.createElement("div");
    box.className = "mp-sheet";
    document.body.appendChild(box);
    for (const v of ["rest", ...Mouthpiece.VISEMES]) {
      const cell = document.createElement("div");
      cell.className = "mp-stage";
      box.appendChild(cell);
      const c = Mouthpiece.createCharacter(cell, Object.assign({}, opts, { size: Math.min(opts.size, 200) }));
      v === "rest" ? c.rest() : c.set(v);
      const name = document.createElement("div");
      name.className = "mp-name";
      name.textContent = v;
      cell.appendChild(name);
    }
  }
})();

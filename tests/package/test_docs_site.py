"""The documentation site (``make docs``) built as CI builds it and opened as a reader would.

The build runs Sphinx with warnings as errors (``-W``) into a temporary folder, once for the
module, as on a fresh clone (no figures of ``make reproduce``): the quick analysis scripts
(``RENDERED`` in docs/conf.py) are run by the build, so the gallery has real images to show,
and the other scripts show their note. The references: the ``_PUBLIC`` table of
``brakectl/__init__.py`` (a page per name, with the name's own docstring), the
``analyses/fig*.py`` on disk (a gallery page each, with its code; the PNGs each rendered
script wrote), and headless Chromium (Debian's ``chromium``; skipped where it is missing,
``.ci/run`` installs it), which loads every page from a local HTTP server: no request fails,
no error reaches the console (uncaught exceptions, ``console.error``, resources that fail to
load), every image decodes, and the search page finds ``critical_speeds``.
"""

from __future__ import annotations

import html
import http.server
import importlib.util
import inspect
import json
import os
import re
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest

import brakectl

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHEAP = "fig13_mesh_stiffness"
"""A script the build runs (``RENDERED`` in docs/conf.py) with one figure."""

pytestmark = pytest.mark.slow  # one xdist worker: tests/conftest.py groups module fixtures


def _conf():
    """docs/conf.py as a module (its helpers: which figures a script wrote, references)."""
    spec = importlib.util.spec_from_file_location("brakectl_docs_conf", DOCS / "conf.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The site built once for the module, as on a fresh clone: no figures of
    ``make reproduce`` (an empty ``BRAKECTL_FIGURES``), so the quick scripts are run."""
    tmp = tmp_path_factory.mktemp("site")
    (tmp / "no-figures").mkdir()
    env = {**os.environ, "BRAKECTL_FIGURES": str(tmp / "no-figures")}
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b",
                           "html", "-d", str(tmp / "doctrees"), str(DOCS), str(tmp / "html")],
                          capture_output=True, text=True, env=env, cwd=ROOT, check=False)
    return done, tmp / "html", tmp / "gallery-run"


@pytest.fixture(scope="module")
def built(site):
    done, out, _ = site
    assert done.returncode == 0 and not done.stderr.strip(), done.stderr[-3000:]
    return out


def test_the_site_builds_with_warnings_as_errors(built):
    assert (built / "index.html").is_file() and (built / "search.html").is_file()


def _text(path: Path) -> str:
    """The visible text of a page (tags dropped, entities read)."""
    body = re.sub(r"<(script|style)\b.*?</\1>", " ", path.read_text(encoding="utf-8"),
                  flags=re.S)
    return html.unescape(re.sub(r"<[^>]+>", "", body))


def test_every_public_name_has_a_page_with_its_docstring(built):
    for name in brakectl.__all__:
        page = built / "api" / f"{name}.html"
        assert page.is_file(), name
        assert f'id="brakectl.{name}"' in page.read_text(encoding="utf-8"), name
        first = inspect.getdoc(getattr(brakectl, name)).split("\n\n")[0]
        first = re.sub(r":\w+(:\w+)?:`~?", "`", first)  # roles (:attr:`x`) are markup
        words = re.findall(r"[A-Za-z]{4,}", first)[:6]  # words of the summary
        text = " ".join(_text(page).split())
        assert words and all(w in text for w in words), (name, words)


def test_every_figure_script_has_a_gallery_page_with_its_code(built, site):
    # the references: the scripts on disk, and the PNGs each rendered one wrote in its
    # own run folder (found by listing that folder, not by conf.figures_of)
    conf = _conf()
    run = site[2]
    assert CHEAP in conf.RENDERED
    for script in sorted((ROOT / "analyses").glob("fig*.py")):
        page = built / "gallery" / f"{script.stem}.html"
        assert page.is_file(), script.name
        text = _text(page)
        code = [line.strip() for line in script.read_text(encoding="utf-8").splitlines()
                if line.strip().startswith(("def ", "import ", "from "))]
        assert code and all(line in text for line in code), script.name
        images = re.findall(r'<img [^>]*src="([^"]+)"', page.read_text(encoding="utf-8"))
        shown = sorted(Path(src).name for src in images if "figures/" in src
                       or "_images/" in src)
        if script.stem in conf.RENDERED:
            written = sorted(p.name for p in (run / script.stem / "analyses" / "out").iterdir()
                             if p.suffix == ".png")
            assert written and shown == written, script.name
            assert "while this site was built" in text, script.name
        else:
            assert shown == [], script.name
            assert "has not been run in this tree" in text, script.name
    assert not (run / CHEAP / "stderr.txt").read_text(encoding="utf-8").strip()


def test_a_gallery_script_that_fails_or_overruns_is_a_warning(tmp_path, caplog, monkeypatch):
    # planted scripts: one raises, one sleeps past the limit, one draws a figure
    conf = _conf()
    folder = tmp_path / "analyses"
    folder.mkdir()
    (folder / "fig_broken.py").write_text("raise RuntimeError('planted')\n", encoding="utf-8")
    (folder / "fig_slow.py").write_text("import time\ntime.sleep(60)\n", encoding="utf-8")
    (folder / "fig_fine.py").write_text(
        "from pathlib import Path\nimport matplotlib.pyplot as plt\n"
        "out = Path(__file__).parent / 'out'\nout.mkdir()\n"
        "plt.plot([0, 1]); plt.savefig(out / 'fig_fine.png')\nprint('drawn')\n",
        encoding="utf-8")
    scripts = sorted(folder.glob("fig_*.py"))  # broken, fine, slow
    with caplog.at_level("WARNING"):
        done = conf.render(scripts[:2], tmp_path / "run")
        monkeypatch.setattr(conf, "RENDER_LIMIT", 1.0)
        assert conf.render(scripts[2:], tmp_path / "run") == {}
    assert sorted(done) == ["fig_fine"]
    assert (done["fig_fine"] / "fig_fine.png").is_file()
    assert (tmp_path / "run" / "fig_fine" / "stdout.txt").read_text(encoding="utf-8") == \
        "drawn\n"
    messages = " | ".join(r.getMessage() for r in caplog.records)
    assert "fig_broken.py failed" in messages and "planted" in messages
    assert "fig_slow.py did not finish in 1 s" in messages
    # a second call with the same code runs nothing again
    (tmp_path / "run" / "fig_fine" / "stdout.txt").write_text("kept", encoding="utf-8")
    assert sorted(conf.render(scripts[1:2], tmp_path / "run")) == ["fig_fine"]
    assert (tmp_path / "run" / "fig_fine" / "stdout.txt").read_text(encoding="utf-8") == "kept"


def test_a_reference_to_a_missing_name_is_not_taken_for_an_internal_one():
    # the build's one relaxation (a real internal name shown as code, without a page) must
    # not cover a name that does not exist: such a reference stays a warning, -W fails
    conf = _conf()
    assert conf._find("brakectl.models.family.MATRICES")
    assert conf._find("brakectl.stability.engines.interval_certificate")
    assert conf._find("brakectl.CriticalSpeeds.speed_range")  # a dataclass field
    assert not conf._find("brakectl.plot.plot_pole_map")  # the five .plot() docstrings had it
    assert not conf._find("brakectl.models.family.NO_SUCH_NAME")


def test_links_between_repository_files_become_links_between_pages(tmp_path):
    conf = _conf()
    readme = ROOT / "README.md"
    assert conf._page_link(readme, "docs/model.md", "index") == "model.md"
    assert conf._page_link(readme, "examples/", "index") == "examples.md"
    assert conf._page_link(readme, "analyses/README.md#x", "index") == "analyses.md#x"
    assert conf._page_link(readme, "#set-up", "index") == "#set-up"
    with pytest.raises(ValueError, match="has no page on the site"):
        conf._page_link(readme, "brakectl/__init__.py", "index")


# -- in Chromium ----------------------------------------------------------------------------

CATCH = """<script>window.__errors = [];
addEventListener("error", e => __errors.push(e.message || ("failed to load " +
  (e.target && (e.target.src || e.target.href)))), true);
addEventListener("unhandledrejection", e => __errors.push("unhandled rejection " + e.reason));
const __consoleError = console.error;
console.error = (...a) => { __errors.push(a.map(String).join(" ")); __consoleError(...a); };
</script>"""
"""Put first into every page the test server sends: records what a console would show as
an error (uncaught exceptions, ``console.error``, an image, script or style that fails)."""

DRIVER = """<!doctype html><html><head><link rel="icon" href="data:,"></head>
<body><pre id="probe"></pre><script>
const pages = %s;
const frame = document.createElement("iframe");
frame.style.width = "1200px"; frame.style.height = "900px";
document.body.appendChild(frame);
const sleep = ms => new Promise(ok => setTimeout(ok, ms));
const load = url => Promise.race([
  new Promise(ok => { frame.onload = () => ok(true); frame.src = url; }), sleep(60000)]);
(async () => {
  const out = [];
  for (const url of pages) {
    const loaded = await load(url);
    await sleep(100);
    const doc = frame.contentDocument, win = frame.contentWindow;
    const imgs = [];
    for (const im of doc.querySelectorAll("img")) {
      let ok = im.complete && im.naturalWidth > 0;
      try { await im.decode(); } catch (e) { ok = false; }
      imgs.push({src: im.getAttribute("src"), ok, width: im.naturalWidth});
    }
    let hits = [];
    if (url.includes("search.html")) {
      for (let i = 0; i < 100 && !hits.length; i++) {
        await sleep(200);
        hits = [...doc.querySelectorAll("#search-results li a")].map(a => a.textContent);
      }
    }
    out.push({url, t: Math.round(performance.now()), title: doc.title,
              h1: (doc.querySelector("h1") || {}).textContent || "",
              errors: (loaded ? [] : ["no load event in 60 s"]).concat(
                win.__errors || ["no error catcher: the page did not load"]), imgs, hits});
    document.getElementById("probe").textContent = JSON.stringify(out);  // so far
  }
  document.getElementById("probe").dataset.done = "yes";
})();
</script></body></html>"""


class _Server(http.server.ThreadingHTTPServer):
    daemon_threads = True


def _handler(root: Path, log: list):
    class Handler(http.server.SimpleHTTPRequestHandler):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, directory=str(root), **kwargs)

        def send_head(self):
            path = Path(self.translate_path(self.path))
            if path.suffix == ".html" and path.is_file() and path.name != "_driver.html":
                body = path.read_bytes().replace(b"<head>", b"<head>" + CATCH.encode(), 1)
                self.send_response(200)
                self.send_header("Content-Type", "text/html; charset=utf-8")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)
                return None
            return super().send_head()

        def log_request(self, code="-", size="-"):
            log.append((self.path, int(code) if str(code).isdigit() else code))

        def log_message(self, *args):
            pass

    return Handler


def _drive(url: str, profile: Path, limit: float = 400.0) -> tuple[str, str, bool]:
    """Open ``url`` in headless Chromium and wait (real time, at most ``limit`` s) until the
    driver page marks its probe done: ``(probe text, Chromium's log, finished)``.

    Chromium is steered over ``--remote-debugging-pipe`` (the DevTools protocol: JSON
    messages ending in NUL on its descriptors 3 and 4), so no virtual time is involved: a
    ``--virtual-time-budget`` run skips ahead over the driver's waits, and on a loaded
    machine stopped at a different page each run."""
    import fcntl
    import select
    import signal
    import time

    def high(fd):  # a copy numbered 10 or above, so that dup2 to 3 and 4 clobbers neither
        copy = fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 10)
        os.close(fd)
        return copy

    to_chromium, chromium_in = map(high, os.pipe())
    chromium_out, from_chromium = map(high, os.pipe())

    log = open(profile.parent / "chromium.log", "w+", encoding="utf-8")  # noqa: SIM115
    null = os.open(os.devnull, os.O_RDONLY)
    # posix_spawn, not Popen(preexec_fn=...): the HTTP server's thread is running, and the
    # descriptors 3 and 4 are set up by the spawn itself (copies of inheritable ends)
    pid = os.posix_spawn(
        CHROMIUM,
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--remote-debugging-pipe",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--no-first-run", f"--user-data-dir={profile}", "--window-size=1300,1000",
         "--enable-logging=stderr", "--v=0", "about:blank"],
        os.environ,
        file_actions=[(os.POSIX_SPAWN_DUP2, null, 0), (os.POSIX_SPAWN_DUP2, log.fileno(), 1),
                      (os.POSIX_SPAWN_DUP2, log.fileno(), 2),
                      (os.POSIX_SPAWN_DUP2, to_chromium, 3),
                      (os.POSIX_SPAWN_DUP2, from_chromium, 4)])
    os.close(null)
    os.close(to_chromium)
    os.close(from_chromium)
    buffer = b""
    counter = iter(range(1, 1 << 30))
    deadline = time.monotonic() + limit

    def call(method, session=None, **params):
        nonlocal buffer
        ident = next(counter)
        message = {"id": ident, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        os.write(chromium_in, json.dumps(message).encode() + b"\0")
        while True:
            while b"\0" not in buffer:
                wait = deadline - time.monotonic()
                if wait <= 0 or not select.select([chromium_out], [], [], wait)[0]:
                    raise TimeoutError(f"no answer to {method} in {limit:g} s")
                chunk = os.read(chromium_out, 1 << 16)
                if not chunk:
                    raise RuntimeError(f"chromium closed the pipe at {method}")
                buffer += chunk
            raw, _, buffer = buffer.partition(b"\0")
            answer = json.loads(raw)
            if answer.get("id") == ident:
                if "error" in answer:
                    raise RuntimeError(f"{method}: {answer['error']}")
                return answer["result"]

    probe, done = "", False
    try:
        target = call("Target.createTarget", url=url)["targetId"]
        session = call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        read = ("(p => p ? JSON.stringify([p.dataset.done === 'yes', p.textContent]) : "
                "'[false, \"\"]')(document.getElementById('probe'))")
        while time.monotonic() < deadline:
            value = call("Runtime.evaluate", session, expression=read, returnByValue=True)
            done, probe = json.loads(value["result"]["value"])
            if done:
                break
            time.sleep(0.5)
        try:
            call("Browser.close")
        except (RuntimeError, TimeoutError):
            pass
    finally:
        os.close(chromium_in)  # Chromium exits when its pipe closes, if Browser.close failed
        for _ in range(300):
            if os.waitpid(pid, os.WNOHANG)[0]:
                break
            time.sleep(0.1)
        else:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        os.close(chromium_out)
        log.seek(0)
        text = log.read()
        log.close()
    return probe, text, done


@pytest.fixture(scope="module")
def browsed(built, tmp_path_factory):
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (.ci/run installs it)")
    pages = sorted(p.relative_to(built).as_posix() for p in built.rglob("*.html")
                   if not p.relative_to(built).as_posix().startswith("_"))
    urls = [f"/{p}" for p in pages] + ["/search.html?q=critical_speeds"]
    (built / "_driver.html").write_text(DRIVER % json.dumps(urls), encoding="utf-8")
    log: list = []
    server = _Server(("127.0.0.1", 0), _handler(built, log))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    tmp = tmp_path_factory.mktemp("chromium")
    try:
        probe, stderr, finished = _drive(
            f"http://127.0.0.1:{server.server_address[1]}/_driver.html", tmp / "profile")
    finally:
        server.shutdown()
        server.server_close()
    assert probe, "the driver visited no page: " + stderr[-2000:]
    visits = json.loads(probe)
    assert finished, (f"the driver stopped after {visits[-1]['url']} ({len(visits)} pages, "
                      f"{visits[-1]['t']} ms): " + stderr[-2000:])
    return {"pages": pages, "visits": visits, "requests": log, "stderr": stderr}


def test_every_page_loads_without_errors(browsed):
    visits = browsed["visits"]
    assert [v["url"] for v in visits[:-1]] == [f"/{p}" for p in browsed["pages"]]
    assert len(browsed["pages"]) > len(brakectl.__all__)  # the API pages and the rest
    failed = sorted({(path, code) for path, code in browsed["requests"]
                     if code not in (200, 304)})  # 304: from the browser's cache
    assert failed == []
    errors = {v["url"]: v["errors"] for v in visits if v["errors"]}
    assert errors == {}
    uncaught = [line for line in browsed["stderr"].splitlines()
                if ":CONSOLE" in line and "Uncaught" in line]
    assert uncaught == []
    for v in visits[:-1]:
        assert v["title"] and v["h1"].strip(), v["url"]  # a page, not an empty frame


def test_the_gallery_images_are_there_and_decode(browsed):
    shown = {v["url"]: v["imgs"] for v in browsed["visits"] if "/gallery/" in v["url"]}
    figure = [im for im in shown[f"/gallery/{CHEAP}.html"] if "figures/" in im["src"]
              or "_images/" in im["src"]]
    assert len(figure) == 1 and figure[0]["width"] > 1000, figure  # 300 dpi, A4 width
    assert [im for imgs in shown.values() for im in imgs if not im["ok"]] == []
    index = [im for im in shown["/gallery/index.html"] if CHEAP in im["src"]]
    assert len(index) == 1 and index[0]["ok"]


def test_the_search_finds_critical_speeds(browsed):
    hits = browsed["visits"][-1]["hits"]
    assert hits, "no search results"
    assert any(h.strip() == "critical_speeds" for h in hits), hits[:10]

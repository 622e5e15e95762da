"""The report as a reader sees it: HTML rendered in headless Chromium, PDF pages and text."""

import json
import re
import shutil
import subprocess

import pytest
from pypdf import PdfReader

import brakectl
from brakectl import cli
from brakectl.report.build import ReportSettings, build_report
from brakectl.report.sections.brake import SECTIONS

TITLES = ["Parameters", "Critical speeds per phase angle", "Root locus over speed",
          "Stability map (speed x friction)", "Stability boundaries",
          "Sensitivity of the critical speed", "Modes of the coupled system",
          "Time responses and spectra", "Floquet stability of the periodic coupled model",
          "Squeal amplitude and persistence: limit cycles with pad lift-off",
          "Paper versus model"]
IDS = ["parameters", "critical-speeds", "root-locus", "stability-map", "boundaries",
       "sensitivity", "modal-table", "time-responses", "floquet", "limit-cycles",
       "comparison"]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

PROBE = """
<pre id="probe"></pre>
<script>
(async () => {
  const box = e => { const r = e.getBoundingClientRect(); return [r.width, r.height]; };
  const sections = [...document.querySelectorAll("section")].map(s => ({
    id: s.id, title: s.querySelector("h2").textContent, size: box(s),
    notes: [...s.querySelectorAll(".note")].map(n => n.textContent)}));
  const figures = [...document.querySelectorAll("figure")].map(f => ({
    svg: box(f.querySelector("svg") || f), caption: f.querySelector("figcaption").textContent}));
  const imgs = [...document.querySelectorAll("img")].map(i => i.complete && i.naturalWidth > 0);
  const hrefs = [...document.querySelectorAll("svg image")].map(
    i => i.getAttribute("href") || i.getAttribute("xlink:href"));
  const loaded = await Promise.all(hrefs.map(h => new Promise(ok => {
    const im = new Image(); im.onload = () => ok(im.naturalWidth > 0); im.onerror = () => ok(false);
    im.src = h; })));
  document.getElementById("probe").textContent = JSON.stringify(
    {sections, figures, imgs, svgImages: loaded, hrefs: hrefs.map(h => (h || "").slice(0, 22))});
})();
</script>
"""


@pytest.fixture(scope="session")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("out") / "report"
    folder = build_report(brakectl.preset("paper"), out, settings=ReportSettings.quick(),
                          source="preset paper")
    assert folder == out.resolve()  # the folder given is the report folder, as --out DIR
    return folder


@pytest.fixture(scope="session")
def rendered(report, tmp_path_factory):
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (.ci/run installs it)")
    tmp = tmp_path_factory.mktemp("chromium")
    page = tmp / "page.html"
    page.write_text((report / "report.html").read_text(encoding="utf-8")
                    .replace("</body>", PROBE + "</body>"), encoding="utf-8")
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--no-first-run", f"--user-data-dir={tmp / 'profile'}", "--window-size=1200,900",
           "--virtual-time-budget=15000", "--dump-dom", page.as_uri()]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=True).stdout
    m = re.search(r'<pre id="probe">(.*?)</pre>', dom, re.S)
    assert m and m.group(1), "the probe script did not run"
    return json.loads(m.group(1).replace("&quot;", '"').replace("&amp;", "&")
                      .replace("&lt;", "<").replace("&gt;", ">"))


def test_files_complete(report):
    assert sorted(p.name for p in report.iterdir()) == ["report.html", "report.pdf"]
    assert not [p for p in report.parent.iterdir() if p.name.startswith(".")]


def test_html_is_self_contained(report):
    text = (report / "report.html").read_text(encoding="utf-8")
    assert "<script" not in text and "<link" not in text and "<img" not in text
    refs = re.findall(r'(?:src|href)="([^"]*)"', text)
    assert refs and all(r.startswith(("#", "data:image/")) for r in refs), \
        sorted({r[:30] for r in refs if not r.startswith(("#", "data:image/"))})
    assert text.count("<svg") == text.count("<figure")


def test_every_section_renders(rendered):
    assert [s["id"] for s in rendered["sections"]] == IDS
    for s, title in zip(rendered["sections"], TITLES, strict=True):
        assert s["title"].endswith(title)
        assert s["size"][0] > 300 and s["size"][1] > 60, s
        assert not s["notes"], s  # no analysis is replaced by a note


def test_no_broken_images(rendered):
    assert rendered["figures"], "no figure"
    for f in rendered["figures"]:
        w, h = f["svg"]
        assert w > 300 and h > 150, f
    assert all(rendered["imgs"])
    assert rendered["svgImages"] and all(rendered["svgImages"]), rendered["hrefs"]


def _pdf_pages(report):
    return [p.extract_text() for p in PdfReader(report / "report.pdf").pages]


def test_pdf_pages_and_text(report):
    pages = _pdf_pages(report)
    n = len(pages)
    assert len(SECTIONS) + 1 <= n <= 3 * (len(SECTIONS) + 1)
    for i, text in enumerate(pages, start=1):
        assert f"page {i} of {n}" in text
    first = []
    for k, title in enumerate(TITLES, start=1):
        hits = [i for i, t in enumerate(pages) if re.search(rf"^{k} {re.escape(title)}$", t, re.M)]
        assert hits, title
        first.append(hits[0])
    assert first == sorted(first) and len(set(first)) == len(first)  # a page per section


def test_pdf_and_html_state_the_critical_speed(report):
    # spec: paper preset, alpha = pi/6 -> critical speed 6.658 rad/s
    pdf = "\n".join(_pdf_pages(report))
    html = (report / "report.html").read_text(encoding="utf-8")
    speeds = [float(x) for x in re.findall(r"π/6 \(30°\)\s+(\d+\.\d+)", pdf)]
    assert speeds and speeds[0] == pytest.approx(6.658, abs=5e-4)
    assert f"{speeds[0]:.10g}" in html


@pytest.mark.skipif(shutil.which("pdftotext") is None, reason="pdftotext not installed")
def test_pdftotext_reads_every_page(report):
    text = subprocess.run(["pdftotext", "-layout", str(report / "report.pdf"), "-"],
                          capture_output=True, text=True, check=True).stdout
    n = len(PdfReader(report / "report.pdf").pages)
    assert all(f"page {i} of {n}" in text for i in range(1, n + 1))


def test_failed_build_leaves_no_report(tmp_path, monkeypatch):
    previous = tmp_path / "report"
    previous.mkdir()
    (previous / "report.html").write_text("old")

    def boom(doc):
        raise RuntimeError("disk full")

    monkeypatch.setattr("brakectl.report.folder.to_pdf", boom)
    monkeypatch.setattr("brakectl.report.sections.brake.SECTIONS", SECTIONS[:1])
    with pytest.raises(RuntimeError, match="disk full"):
        build_report(brakectl.preset("paper"), tmp_path / "report")
    assert [p.name for p in tmp_path.iterdir()] == ["report"]
    assert [p.name for p in previous.iterdir()] == ["report.html"]
    assert (previous / "report.html").read_text() == "old"


def test_cli_writes_report(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("brakectl.report.sections.brake.SECTIONS", SECTIONS[:2])
    out = tmp_path / "r"
    assert cli.main(["report", "--preset", "paper", "--out", str(out), "--quick"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["report.html", "report.pdf"]
    assert str(out / "report.html") in capsys.readouterr().out


@pytest.mark.parametrize("args, match", [
    (["--params", "{missing}"], "does not exist"),
    (["--params", "{bad}"], "not valid TOML"),
    (["--out", "{file}/sub/report"], "does not exist"),  # missing parents are not created
    (["--out", "{file}/report"], "is a file"),
], ids=["missing-file", "invalid-file", "missing-parent-out", "parent-is-a-file-out"])
def test_cli_bad_input(tmp_path, capsys, args, match):
    bad = tmp_path / "bad.toml"
    bad.write_text("model = \n")
    file = tmp_path / "file"
    file.write_text("")
    paths = {"missing": tmp_path / "nope.toml", "bad": bad, "file": file}
    argv = ["report", *(a.format(**paths) for a in args)]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1

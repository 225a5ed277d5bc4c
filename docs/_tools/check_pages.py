"""Open the built site in headless Chromium as a reader would: console errors, failed requests,
MathJax and figures, screenshots.

    python docs/_tools/check_pages.py site out/screens [page ...]

Serves ``site/`` on 127.0.0.1 (a free port), opens every page (or the ones named, e.g.
``tutorials/01_turbo_chiller/``) with Playwright driving the system's Chromium
(``/usr/bin/chromium``: Debian's ``chromium`` package; Playwright's own browser download is not
needed), and reports per page: console messages of level error or warning, page errors, failed
requests and HTTP errors, whether MathJax typeset the page's math, and images that did not
load. Screenshots of the home page and the first tutorial go to the output folder. Exit status 1
if any page has a problem. Needs ``pip install playwright`` (not a docs dependency: this is a
check, not part of the build).
"""

from __future__ import annotations

import functools
import http.server
import pathlib
import sys
import threading

from playwright.sync_api import sync_playwright

CHROMIUM = "/usr/bin/chromium"
SCREENSHOTS = {"": "home.png", "tutorials/01_turbo_chiller/": "tutorial_01.png"}


def serve(root: pathlib.Path) -> tuple[http.server.ThreadingHTTPServer, str]:
    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):  # the problems are reported per page instead
            pass

    handler = functools.partial(Quiet, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}/"


def check(page, url: str) -> dict:
    problems: list[str] = []
    page.on(
        "console",
        lambda m: problems.append(f"console {m.type}: {m.text}")
        if m.type in ("error", "warning")
        else None,
    )
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url}"))
    page.on(
        "response",
        lambda r: problems.append(f"HTTP {r.status}: {r.url}") if r.status >= 400 else None,
    )
    page.goto(url, wait_until="networkidle")
    math = page.evaluate("document.querySelectorAll('script[type^=\"math/tex\"]').length")
    typeset = 0
    if math:
        page.wait_for_function(
            "window.MathJax && MathJax.Hub && MathJax.Hub.queue && MathJax.Hub.queue.pending === 0"
            " && document.querySelectorAll('.MathJax, .MathJax_Display, .MathJax_CHTML').length"
            " > 0",
            timeout=60_000,
        )
        typeset = page.evaluate(
            "document.querySelectorAll('.MathJax, .MathJax_Display, .MathJax_CHTML').length"
        )
        if page.evaluate("document.querySelectorAll('.MathJax_Error, merror').length"):
            problems.append("MathJax reported a TeX error")
    broken = page.evaluate(
        "[...document.images].filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)"
    )
    problems += [f"image not shown: {src}" for src in broken]
    images = page.evaluate("document.images.length")
    if "/tutorials/" in url and not url.endswith("/tutorials/") and not images:
        problems.append("a tutorial page without a figure")
    return {"problems": problems, "math": math, "typeset": typeset, "images": images}


def main(argv: list[str]) -> int:
    site = pathlib.Path(argv[1] if len(argv) > 1 else "site").resolve()
    out = pathlib.Path(argv[2] if len(argv) > 2 else "out/screens")
    out.mkdir(parents=True, exist_ok=True)
    names = argv[3:] or sorted(
        str(p.parent.relative_to(site)) + "/" if p.parent != site else ""
        for p in site.rglob("index.html")
        if "assets" not in p.parts
    )
    names = ["" if n in ("./", ".") else n for n in names]
    server, base = serve(site)
    failed = 0
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        for name in names:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            result = check(page, base + name)
            if name in SCREENSHOTS:
                page.screenshot(path=str(out / SCREENSHOTS[name]), full_page=False)
            status = "ok" if not result["problems"] else "PROBLEMS"
            print(
                f"{status:8s} /{name}  math {result['typeset']}/{result['math']}  "
                f"images {result['images']}"
            )
            for p in result["problems"]:
                print(f"         {p}")
            failed += bool(result["problems"])
            page.close()
        browser.close()
    server.shutdown()
    print(f"{len(names)} pages, {failed} with problems")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

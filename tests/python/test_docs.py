"""The documentation cannot rot: every relative link in the README and docs/
resolves, and every command line in their code blocks runs as written.

A code block is an indented block after a blank line. Its command lines
(`build/bin/depthgrasp ...`, `PYTHONPATH=... python3 ...`, `LD_LIBRARY_PATH=...`,
a shell here-document) run in order, page by page, from a folder laid out like
the project beside ../shared, and each must exit 0. A block of Python
(`import depthgrasp ...`) runs with the build's module. A block that must not
run here is preceded by `<!-- not run: REASON -->`, and the reason is required.
"""
import os
import pathlib
import re
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PAGES = sorted([ROOT / "README.md", *(ROOT / "docs").glob("*.md"),
                ROOT / "python" / "README.md", ROOT / "notebooks-export" / "README.md",
                ROOT / "firmware" / "arm" / "README.md"])
COMMAND = re.compile(r"^(build/bin/depthgrasp |PYTHONPATH=|LD_LIBRARY_PATH=|scripts/|build/tests/"
                     r"|bash |make )")
NOT_RUN = re.compile(r"<!-- not run: (.+?) -->")
# What a page's commands must leave behind, beyond exiting 0.
OUTPUTS = {
    "python.md": ["aperture.png"],
    "convert.md": ["out/office-tum-clouds/summary.json"],
    "track-and-evaluate.md": ["out/sr305-eval/evaluation.json", "out/open-hand-eval/errors.png"],
    "simulate.md": ["out/pinch-sim/forces.csv", "out/pinch-figures"],
}


def blocks(page):
    """(first line number, lines, reason not run or None) of each indented block."""
    lines = page.read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        if lines[i].startswith("    ") and (i == 0 or not lines[i - 1].strip()):
            start = i
            while i < len(lines) and (lines[i].startswith("    ") or not lines[i].strip()):
                i += 1
            body = [line[4:] for line in lines[start:i]]
            while body and not body[-1].strip():
                body.pop()
            before = next((lines[k] for k in range(start - 1, -1, -1) if lines[k].strip()), "")
            m = NOT_RUN.search(before)
            out.append((start + 1, body, m.group(1) if m else None))
        else:
            i += 1
    return out


def runnable(body):
    """The block as shell commands or Python: ("sh"|"py", [scripts]), or None."""
    if body[0].startswith("import depthgrasp"):
        return "py", ["\n".join(body)]
    if not COMMAND.match(body[0]):
        return None
    if "<<'PY'" in body[0]:
        return "sh", ["\n".join(body)]
    commands, current = [], []
    for line in body:
        part = line.strip()
        if not part and not current:
            continue
        if part.endswith("\\"):
            current.append(part[:-1].rstrip())
            continue
        commands.append(" ".join([*current, part]))
        current = []
    return "sh", commands


def relative_links(page):
    text = re.sub(r"`[^`\n]*`", "", page.read_text())
    return re.findall(r"\]\(([^)\s]+)\)", text)


def anchors(page):
    slugs = set()
    for line in page.read_text().splitlines():
        if line.startswith("#"):
            title = line.lstrip("#").strip().lower()
            slugs.add(re.sub(r"\s", "-", re.sub(r"[^\w\s-]", "", title)))
    return slugs


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_resolves(page):
    for link in relative_links(page):
        if re.match(r"[a-z]+:", link):
            continue
        path, _, anchor = link.partition("#")
        target = (page.parent / path).resolve() if path else page
        assert target.exists(), f"{page.name}: {link}: no such file"
        if anchor and target.suffix == ".md":
            assert anchor in anchors(target), f"{page.name}: {link}: no such heading"


def test_the_readme_stays_short_and_names_every_page():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 250
    for page in (ROOT / "docs").glob("*.md"):
        assert f"docs/{page.name}" in readme, f"README.md does not name docs/{page.name}"


def test_every_block_not_run_says_why_and_every_page_runs_something():
    ran = 0
    for page in PAGES:
        for line, body, reason in blocks(page):
            if reason is not None:
                assert len(reason.split()) >= 3, f"{page.name}:{line}: give the reason"
                assert runnable(body), f"{page.name}:{line}: marked, but no command in it"
            ran += reason is None and runnable(body) is not None
    assert ran >= 20


def sandbox(tmp_path):
    shared = ROOT.parent / "shared"
    if not (shared / "datasets" / "sr305-open-hand").is_dir():
        pytest.skip("../shared/datasets is absent")
    binary = pathlib.Path(os.environ.get("DEPTHGRASP_BIN", ROOT / "build" / "bin" / "depthgrasp"))
    main = tmp_path / "main"
    main.mkdir()
    for name in ("calibration", "datasets", "scenarios", "notebooks-export", "scripts"):
        (main / name).symlink_to(ROOT / name)
    (main / "build").symlink_to(binary.resolve().parents[1])
    (tmp_path / "shared").symlink_to(shared)
    return main


@pytest.mark.parametrize("page", [p for p in PAGES if any(
    r is None and runnable(b) for _, b, r in blocks(p))], ids=lambda p: str(p.relative_to(ROOT)))
def test_every_command_runs_as_written(page, tmp_path):
    if os.environ.get("DEPTHGRASP_SANITIZED") == "1":
        pytest.skip("the docs' commands run once, in the Release suite")
    main = sandbox(tmp_path)
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PYTHONPATH"] = str(main / "build" / "python")
    for line, body, reason in blocks(page):
        kind = runnable(body)
        if reason is not None or kind is None:
            continue
        language, scripts = kind
        for script in scripts:
            argv = [sys.executable, "-c", script] if language == "py" else ["bash", "-c", script]
            p = subprocess.run(argv, cwd=main, env=env, capture_output=True, text=True,
                               timeout=600)
            assert p.returncode == 0, f"{page.name}:{line}: {script}\n{p.stderr[-1500:]}"
    for path in OUTPUTS.get(page.name, []):
        assert (main / path).exists(), f"{page.name}: {path} was not written"
    if page.name == "python.md":  # the example draws what it says: a figure, not an empty file
        from PIL import Image
        with Image.open(main / "aperture.png") as img:
            assert img.size[0] > 300 and img.size[1] > 200

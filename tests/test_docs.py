"""The documentation site `make docs` builds into site/ (issue 28).

Every public name has a docstring and a page; the gallery's examples ran and
show their figures; the tutorial notebook ran; the pages use nothing from
another host; in Chromium the home page, an API page and the gallery load
with no console errors, and the built-in search finds `simulate`.

`make test` runs `make docs` first (strict: a warning fails the build); run
alone, the tests that read the site skip and say so.
"""

from __future__ import annotations

import importlib
import inspect
import os
import re
import shutil
from pathlib import Path

import pytest

import gaitmodes

ROOT = Path(__file__).resolve().parents[1]
SITE = ROOT / "site"
API = ROOT / "docs" / "api.rst"


def public_modules() -> list[str]:
    """The modules the API reference lists (docs/api.rst), and the packages' submodules."""
    import pkgutil

    out = []
    for m in pkgutil.walk_packages(gaitmodes.__path__, "gaitmodes."):
        if any(part.startswith("_") for part in m.name.split(".")[1:]):
            continue
        out.append(m.name)
    return sorted(out)


def names_of(modname: str) -> list[str]:
    mod = importlib.import_module(modname)
    return [n for n in getattr(mod, "__all__", []) if not n.startswith("__")]


def _attr_docs(modname: str) -> dict:
    from sphinx.pycode import ModuleAnalyzer

    try:
        return ModuleAnalyzer.for_module(modname).find_attr_docs()
    except Exception:  # a compiled module has no source to read
        return {}


def has_docstring(modname: str, name: str) -> bool:
    """A docstring of its own: an attribute docstring where it is defined, or the object's."""
    obj = vars(importlib.import_module(modname))[name]
    for other in [modname, *public_modules()]:
        if vars(importlib.import_module(other)).get(name) is not obj:
            continue
        if any(k[1] == name and "".join(v).strip() for k, v in _attr_docs(other).items()):
            return True
    import click

    if isinstance(obj, click.Command):  # the CLI: its help is its docstring
        return bool((obj.help or "").strip())
    ours = inspect.ismodule(obj) or (
        (inspect.isclass(obj) or inspect.isroutine(obj))
        and str(getattr(obj, "__module__", "")).startswith("gaitmodes")
    )
    return ours and bool((obj.__doc__ or "").strip())


def test_every_public_name_has_a_docstring():
    missing = [
        f"{mod}.{name}"
        for mod in ["gaitmodes", *public_modules()]
        for name in names_of(mod)
        if not has_docstring(mod, name)
    ]
    assert missing == []


def test_the_api_page_lists_every_top_level_name_and_module():
    text = API.read_text()
    listed = set(re.findall(r"^   (\S+)$", text, re.M))
    top = {n for n in gaitmodes.__all__ if n != "__version__"}
    assert top <= listed, top - listed
    modules = {m.split(".", 1)[1] for m in public_modules() if m.count(".") == 1}
    assert modules <= listed, modules - listed


def need_site() -> None:
    if not (SITE / "index.html").exists():
        pytest.skip("no site/ (make docs builds it; make test runs it first)")


def page_of(modname: str, name: str) -> Path:
    return SITE / "api" / "generated" / f"{modname}.{name}.html"


def test_every_public_name_has_a_page_with_its_docstring():
    need_site()
    missing = []
    for mod in ["gaitmodes", *public_modules()]:
        for name in names_of(mod):
            page = page_of(mod, name)
            if not page.exists():
                missing.append(str(page.relative_to(SITE)))
                continue
            body = page.read_text()
            # The name's description is on its page: its docstring's first words.
            obj = vars(importlib.import_module(mod))[name]
            ours = inspect.ismodule(obj) or str(getattr(obj, "__module__", "")).startswith(
                "gaitmodes"
            )
            doc = inspect.getdoc(obj) if ours and (callable(obj) or inspect.ismodule(obj)) else None
            if doc:
                lead = re.sub(r":\w+:`~?([^`]*)`", r"\1", doc.split("\n\n")[0])
                first = [w for w in re.findall(r"[A-Za-z]{3,}", lead)][:4]
                words = re.sub(r"<[^>]+>|\s+", " ", body)
                if not all(w in words for w in first):
                    missing.append(f"{page.name} (its docstring's opening: {first})")
    assert missing == []


def test_the_gallery_ran_every_example_and_shows_its_figure():
    need_site()
    examples = sorted((ROOT / "examples").glob("plot_*.py"))
    assert len(examples) >= 6
    for ex in examples:
        page = SITE / "gallery" / f"{ex.stem}.html"
        assert page.exists(), page
        body = page.read_text()
        assert "sphx-glr-single-img" in body or "sphx-glr-multi-img" in body, ex.name
    fig1 = (SITE / "gallery" / "plot_figure1.html").read_text()
    assert "Fig. 1d: horse at ω = 1.5: trot" in fig1  # its printed output


def test_the_tutorial_notebook_was_executed_and_shows_the_results():
    need_site()
    body = (SITE / "tutorial.html").read_text()
    assert ">Simulation</th>" in body and "Ensemble of 128 runs" in body and ">Orbit</th>" in body
    assert "up: walk" in body or "up: " in body  # the transitions it printed


def test_the_pages_use_nothing_from_another_host():
    need_site()
    outside = re.compile(r"""<(?:script|link|img)[^>]+(?:src|href)=["']https?://""", re.I)
    for page in SITE.rglob("*.html"):
        assert not outside.search(page.read_text()), page


def test_the_site_in_chromium_loads_cleanly_and_its_search_finds_simulate():
    need_site()
    sync_api = pytest.importorskip("playwright.sync_api")
    chromium = os.environ.get("GAITMODES_CHROMIUM") or shutil.which("chromium")
    if chromium is None:
        pytest.skip("no Chromium (apt-get install chromium)")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        try:
            for path in (
                "index.html",
                "api/generated/gaitmodes.simulate.html",
                "gallery/index.html",
            ):
                page = b.new_page()
                errors: list[str] = []
                page.on(
                    "console",
                    lambda m, errs=errors: errs.append(m.text) if m.type == "error" else None,
                )
                page.on("pageerror", lambda e, errs=errors: errs.append(str(e)))
                page.goto((SITE / path).as_uri())
                page.wait_for_load_state("load")
                assert page.title(), path
                assert errors == [], (path, errors)
                page.close()
            # The math is typeset (MathJax from the site's own files).
            page = b.new_page()
            page.goto((SITE / "api/generated/gaitmodes.model.html").as_uri())
            page.wait_for_function(
                "document.querySelectorAll('.MathJax, .MathJax_CHTML, mjx-container').length > 0",
                timeout=60_000,
            )
            assert "failed to load" not in page.inner_text("body")
            page.close()
            page = b.new_page()
            page.goto((SITE / "search.html").as_uri() + "?q=simulate")
            page.wait_for_function(
                "document.querySelectorAll('#search-results li, ul.search li').length > 0",
                timeout=60_000,
            )
            hits = (
                page.inner_text("#search-results") if page.query_selector("#search-results") else ""
            )
            assert "simulate" in hits
            page.close()
        finally:
            b.close()

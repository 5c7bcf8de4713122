"""Sphinx configuration of the gaitmodes site (``make docs`` builds it into ``site/``).

Sphinx with the PyData theme, numpydoc for the docstrings, sphinx-gallery for
the examples (executed by the build), MyST-NB for the Markdown pages and the
tutorial notebook (executed too), sphinx-click for the CLI reference. Strict:
``make docs`` passes ``-W``, so a warning (a broken link, a missing page, an
example that fails) fails the build. Offline: no intersphinx, no fonts or
scripts from elsewhere.
"""

from __future__ import annotations

import os
import warnings

import gaitmodes

os.environ.setdefault("MPLBACKEND", "Agg")
warnings.filterwarnings("ignore", message="Matplotlib is currently using agg")

project = "gaitmodes"
author = "The gaitmodes developers"
copyright = "2026, The gaitmodes developers"  # noqa: A001
release = gaitmodes.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_nb",
    "sphinx_gallery.gen_gallery",
    "sphinx_click",
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "jupyter_execute", "gallery/*.ipynb", "gallery/*.py", "**.zip"]
templates_path = ["_templates"]
root_doc = "index"

# --- the API reference: a page for every public name ---------------------------
autosummary_generate = True
autosummary_ignore_module_all = False  # a module's public names are its __all__
# A name the top level re-exports is indexed on its top-level page; its pages
# under the modules that also export it are not indexed again (no duplicates).
autosummary_context = {"top": list(gaitmodes.__all__)}
autodoc_default_options = {"members": True, "inherited-members": False, "show-inheritance": True}
autodoc_typehints = "none"  # numpydoc writes the types from the docstrings
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()

# --- Markdown and notebooks ------------------------------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
nb_execution_mode = "force"  # the tutorial is run by every build
nb_execution_raise_on_error = True
nb_execution_timeout = 300
nb_merge_streams = True

# --- the gallery: examples/plot_*.py, executed, their figures and output embedded ------
sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "capture_repr": ("_repr_html_", "__repr__"),
    "within_subsection_order": "FileNameSortKey",
    "show_memory": False,
    "show_signature": False,
    "write_computation_times": False,  # its page loads a table script from a CDN
}

# --- math, offline: MathJax 2.7 from the jupyter-server-mathjax wheel ------------------
# (`make docs` installs it without its dependencies: only its static files are used,
# copied beside the pages, so no page loads a script from a CDN).
def _mathjax() -> str:
    import importlib.util
    import shutil
    from pathlib import Path

    spec = importlib.util.find_spec("jupyter_server_mathjax")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("make docs installs jupyter-server-mathjax (pip install --no-deps)")
    src = Path(next(iter(spec.submodule_search_locations))) / "static"
    dst = Path(__file__).parent / "_mathjax" / "mathjax"
    if not (dst / "MathJax.js").exists():
        shutil.copytree(src, dst, dirs_exist_ok=True)
    return str(dst.parent)


html_static_path_math = [_mathjax()]
mathjax_path = "mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full"
# The bundle carries the STIX-Web fonts only (not MathJax's TeX fonts).
mathjax2_config = {
    "HTML-CSS": {"availableFonts": [], "webFont": "STIX-Web", "imageFont": None},
    "SVG": {"font": "STIX-Web"},
}

# --- the theme: offline --------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"gaitmodes {release}"
html_static_path: list[str] = html_static_path_math
html_show_sourcelink = False
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "navbar_align": "left",
    "header_links_before_dropdown": 4,
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
    "secondary_sidebar_items": ["page-toc"],
}
html_context = {"default_mode": "light"}
nitpicky = False
# numpydoc's Attributes sections make each name a Python reference; a name such as
# ``t`` or ``gait`` belongs to several classes, and Sphinx warns that it is ambiguous.
# Only those are suppressed: a broken page link (ref.doc, myst) stays an error.
suppress_warnings = ["ref.python"]

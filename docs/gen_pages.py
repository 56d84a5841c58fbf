"""Build-time pages of the site (mkdocs-gen-files runs this file): see training.site.pages."""

from pathlib import Path

import mkdocs_gen_files

from training.site.pages import generate

generate(mkdocs_gen_files.open, Path(__file__).resolve().parent.parent)

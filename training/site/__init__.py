"""The documentation site's generators (``mkdocs.yml``, ``docs/gen_pages.py``): the env
cards (:mod:`training.site.cards`), the generated pages (:mod:`training.site.pages`), the
Markdown extensions for equations and reST roles (:mod:`training.site.mathml`,
:mod:`training.site.roles`), the animations (:mod:`training.site.media`) and the browser
check (:mod:`training.site.browse`)."""

# The documentation site: `pip install -e ".[docs]"`, then `mkdocs serve` (or
# `mkdocs build --strict`, as .ci/run does). Pages marked (generated) are written at build
# time from the code by docs/gen_pages.py (training.site.pages).
site_name: seff-gym
site_description: Gymnasium benchmark for drag-area control of satellites
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  gen_pages.py
theme:
  name: material
  font: false  # no Google Fonts: the site loads nothing from the network
  features:
    - navigation.sections
    - content.code.copy
plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_pages.py
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: false
            show_if_no_docstring: false
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.superfences
  - training.site.mathml
  - training.site.roles
nav:
  - Home: index.md
  - Environments:
      - envs/index.md
      - SeffTracking-v0: envs/SeffTracking-v0.md
      - SeffSunTracking-v0: envs/SeffSunTracking-v0.md
      - SeffTrackingFlight-v0: envs/SeffTrackingFlight-v0.md
      - SeffSunTrackingFlight-v0: envs/SeffSunTrackingFlight-v0.md
      - DragFormation-v0: envs/DragFormation-v0.md
      - DragConstellation-v0: envs/DragConstellation-v0.md
  - Guides:
      - Physics: physics.md
      - Geometry: geometry.md
      - Satellite gallery: gallery.md
      - Flight plant: flight_plant.md
      - Formation: formation.md
      - Constellation: constellation.md
      - Baselines: baselines.md
      - Learning: learning.md
      - Expert datasets: datasets.md
      - Tuning: tuning.md
      - Limits: limits.md
      - Speed: speed.md
      - Security: security.md
  - Figures: figures.md
  - API reference:
      - Engine: api/engine.md
      - Dynamics: api/dynamics.md
      - Environments: api/envs.md
      - Baselines: api/baselines.md
      - Training: api/training.md
  - Changelog: changelog.md

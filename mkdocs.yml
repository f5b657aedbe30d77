site_name: spheroid
site_description: Chemomechanical growth of tumour spheroids — simulation, calibration, equilibria and sweeps
site_url: https://spheroid-dev.github.io/spheroid/
repo_url: https://github.com/spheroid-dev/spheroid
repo_name: spheroid-dev/spheroid
edit_uri: ""
copyright: BSD-3-Clause — the spheroid developers

theme:
  name: material
  font: false              # no Google Fonts: the site works offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest

hooks:
  - tools/docs/hooks.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: false
            separate_signature: true
            filters: ["!^_"]
            heading_level: 2

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.details

extra_javascript:
  - javascripts/mathjax.js
  - javascripts/mathjax/tex-mml-chtml.js   # MathJax 3.2.2, bundled: no CDN, works offline

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorials:
      - Gel release: tutorials/gel-release.md
      - A pressure experiment (2000 Pa): tutorials/pressure.md
      - Fitting your own CSV: tutorials/fit-your-data.md
      - Model comparison: tutorials/model-comparison.md
      - A sweep on a local Dask cluster: tutorials/dask-sweep.md
      - The equilibrium phase diagram: tutorials/phase-diagram.md
  - User guide:
      - Calibration (spheroid fit): fitting.md
      - Posterior inference (spheroid infer): inference.md
      - Which experiment next (spheroid design, sensitivity): design.md
      - Growth laws: growth-laws.md
      - Structure (beyond the radius): structure.md
      - Sweeps at scale (spheroid sweep): sweeps.md
      - Running on a cluster (SLURM, PBS): cluster.md
      - Equilibrium radii: equilibrium.md
      - Axisymmetric growth: axisymmetric.md
      - The compressible model: compressible.md
      - Loads and plug-in loads: loads.md
      - One run, and paths into it: runs.md
      - Extending spheroid: extending.md
  - Theory: theory.md
  - Configuration reference: reference/configuration.md
  - Gallery (the paper's figures): gallery.md
  - Verification and benchmarks: verification.md
  - API reference:
      - Overview (spheroid): api/index.md
      - Models and formulas: api/model.md
      - Solvers: api/solvers.md
      - Data and calibration: api/fitting.md
      - Equilibrium and sweeps: api/analysis.md
  - Citing spheroid: citing.md

site_name: pneuvib
site_description: Design toolkit for pneumatically actuated vibratory machines built as parallel mechanisms
repo_name: pneuvib
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks.py
use_directory_urls: false  # the built site opens from the file system, offline

theme:
  name: material
  font: false  # no web fonts: the site references no outside host
  features:
    - navigation.sections
    - content.code.copy

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            members_order: source
            merge_init_into_class: true
            docstring_options:
              warn_missing_types: false
  - mkdocs-jupyter:
      include: ["*.ipynb"]
      execute: true
      allow_errors: false  # a cell that fails fails the build (tests/test_notebooks.py relies on it)
      cache: false  # every build executes against the package as it is
      include_source: false
      include_requirejs: false
      ignore_h1_titles: true

extra:
  generator: false  # no "Made with" link to an outside site

hooks:
  - docs/hooks.py

markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The machine file: machine-file.md
  - The command line: cli.md
  - The Python API: api.md
  - The model: model.md
  - Validation: validation.md
  - Results: results.md
  - Benchmarks: benchmarks.md
  - Notebooks:
      - Design studio: notebooks/00_design_studio.ipynb
      - Kinematics: notebooks/01_kinematics.ipynb
      - Dynamics: notebooks/02_dynamics.ipynb
      - Optimisation: notebooks/03_optimisation.ipynb
      - Pneumatics: notebooks/04_pneumatics.ipynb
      - Conveying: notebooks/05_conveying.ipynb
      - Machine design: notebooks/06_machine_design.ipynb
      - Spatial machines: notebooks/07_spatial.ipynb
      - Screening: notebooks/08_screening.ipynb
      - DEM: notebooks/09_dem.ipynb

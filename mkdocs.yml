# The documentation site: `make docs` generates the pages read off the code (docs/generate.py), then builds
# into site/ with warnings as errors. mkdocs-material for the pages, mkdocstrings for the API reference from the
# docstrings (Google style, as the code writes them), mkdocs-jupyter for the notebooks, run at build time in
# their short mode (BASESENSE_SHORT=1: docs/generate.py --notebooks runs them before the build).
site_name: basesense
site_description: Force control of industrial robots through sensors at the robot's base, in pydrake
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocs-jupyter:
      execute: false  # docs/generate.py --notebooks executed them, from the repository's root
      include_source: true
      include: ["notebooks/*.ipynb"]
  - mkdocstrings:
      handlers:
        python:
          paths: [build/docs_src]
          options:
            docstring_style: google
            # The docstrings give units in prose ("[N·m]"), and some group parameters ("k_z, k_xy: ..."), which
            # Google style does not: neither is an error of the code.
            docstring_options:
              warn_missing_types: false
              warn_unknown_params: false
            show_source: false
            show_root_heading: false
            show_if_no_docstring: false
            members_order: source
            filters: ["!^_"]
            heading_level: 2
exclude_docs: |
  generate.py
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts: concepts.md
  - Command line: command-line.md
  - Your own arm and sensor: extending.md
  - Layout of the code: layout.md
  - Scenarios and studies:
      - Registry: generated/registry.md
      - Calibration: studies/calibration.md
      - Estimators: studies/estimators.md
      - Base sensor control: studies/bsc.md
      - The Titan II: studies/titan2.md
      - The iCub arm: studies/icub.md
      - Tool change and insertion: studies/insertion.md
      - Stiff contact and stability: studies/stability.md
      - Base-sensor design: studies/design.md
      - On a cluster: studies/cluster.md
  - Notebooks:
      - Getting started: notebooks/00_getting_started.ipynb
      - Linearize and sweep: notebooks/01_linearize_and_sweep.ipynb
      - Calibration: notebooks/02_sensor_calibration.ipynb
      - Estimation: notebooks/03_estimation.ipynb
      - BSC friction tracking: notebooks/04_bsc_friction_tracking.ipynb
      - Tool change insertion: notebooks/05_tool_change_insertion.ipynb
      - Stiff contact stability: notebooks/06_stiff_contact_stability.ipynb
      - Build your own diagram: notebooks/07_build_your_own_diagram.ipynb
  - Reference:
      - Commands: generated/commands.md
      - API: api/index.md

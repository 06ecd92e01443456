site_name: iicontrol
site_description: Immersion and Invariance control, observers and adaptive control for quadrotor UAVs and directional drilling
docs_dir: docs
site_dir: site
exclude_docs: |
  hooks.py
hooks:
  - docs/hooks.py
validation:
  links:
    not_found: warn
    anchors: warn
theme:
  name: readthedocs
  navigation_depth: 3
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [!relative $config_dir]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            docstring_options:
              returns_named_value: false
              returns_multiple_items: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - Command line: cli.md
  - Tuning gains: tuning.md
  - Model and equations: model.md
  - Run directories: run-directories.md
  - Errors and exit codes: errors.md
  - Quantities and units: quantities.md
  - Thesis errata: errata.md
  - Design: design.md
  - Extending: extending.md
  - Examples: examples.md
  - API reference:
      - Overview: api/index.md
      - iicontrol.api: api/api.md
      - Quadrotor simulation and configuration: api/quadrotor.md
      - Controllers: api/controllers.md
      - Drilling: api/drilling.md
      - Scenarios: api/scenarios.md
      - Analysis: api/analysis.md
      - python-control: api/interop-control.md
      - Gymnasium environment: api/interop-gym.md
      - Results: api/result.md
      - Errors: api/errors.md

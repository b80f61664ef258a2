# The documentation site: `mkdocs build --strict` (warnings are errors), or `mkdocs serve`.
# The versions are pinned in the `docs` extra of pyproject.toml; tests/test_docs.py builds it.
site_name: granulargas
site_description: Event-driven simulation of driven, dissipative granular gases
docs_dir: docs
site_dir: build/site
strict: true
exclude_docs: |
  /_ext/
theme:
  name: readthedocs
  highlightjs: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - !relative $config_dir/docs/_ext/griffe_granulargas.py
            docstring_style: numpy
            show_root_heading: true
            show_root_full_path: true
            heading_level: 3
            members_order: source
            merge_init_into_class: true
            show_source: false
            show_if_no_docstring: false
markdown_extensions:
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.snippets:
      base_path: [!relative $config_dir]
      check_paths: true
  - mkdocs-click
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts: concepts.md
  - Examples: examples.md
  - Commands: commands.md
  - Parameters: parameters.md
  - API reference: api.md
  - Design notes:
      - The event-driven engine: engine.md
      - "Driven gases: heating, warm-up, sampling": driven.md
      - The mean-field model: meanfield.md
      - Parameter sweeps: sweeps.md
      - "Particle models: mixtures, rough disks": particles.md
      - "Restitution laws, mean-field particle models, kinetic theory": restitution.md
      - Reproducing the figures: figures.md
  - Reproduction:
      - The figures: paper-figures.md
      - The report: reproduction/REPRODUCTION.md
      - "Sensitivity: which modelling choices move each disagreement": reproduction/SENSITIVITY.md
      - The validation report: validation/VALIDATION.md
      # (a page missing from nav, like a missing page in nav, fails the strict build)

site_name: ecoacc
site_description: Ecological Adaptive Cruise Control (ECO-ACC) after Bae et al. 2019
docs_dir: docs
strict: true
theme:
  name: mkdocs
  navigation_depth: 3
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Your own corridor:
      - Scenarios: scenarios.md
      - Scenario file reference: schema.md
      - SUMO and maps: sumo.md
      - Real signal data: signal-data.md
  - Controllers: controllers.md
  - V2I and actuated signals: v2i.md
  - "Software in the loop": sil.md
  - Reliability: reliability.md
  - Figures and reports: figures.md
  - Results: results.md
  - Architecture: architecture.md
  - Python API: api.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
            show_signature_annotations: true
            separate_signature: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code

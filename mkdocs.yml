site_name: cr_design
site_description: Design single-motor tendon-driven continuum robots that bend into a target curve
repo_name: cr_design
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      primary: indigo
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorial (notebook): tutorial.md
  - Concepts:
      - Frames and conventions: concepts/frames.md
      - The two models: concepts/models.md
      - Targets: concepts/targets.md
      - The error measure: concepts/error.md
      - Friction and calibration: concepts/friction.md
  - How-to:
      - Simulate a design: how-to/simulate.md
      - Optimize a design: how-to/optimize.md
      - The certified grid optimum: how-to/exhaustive.md
      - Verify in Exudyn: how-to/verify.md
      - View the winding: how-to/view.md
      - Build the prototype: how-to/build.md
      - Check a design on robots as built: how-to/robustness.md
      - Drive the motor: how-to/drive.md
      - Calibrate the pulley: how-to/calibrate.md
      - Measure the shape: how-to/measure.md
      - Reproduce the paper: how-to/reproduce.md
      - Run on a Dask cluster: how-to/dask.md
  - The reproduction's figures: figures.md
  - Benchmarks: benchmarks.md
  - API reference:
      - Public API: reference/api.md
      - Designs, targets, errors: reference/design.md
      - Models: reference/models.md
      - Verification: reference/verify.md
      - Optimizer: reference/optimize.md
      - Robustness: reference/robustness.md
      - Build sheet: reference/buildsheet.md
      - Measurement: reference/measure.md
      - Hardware: reference/hardware.md
      - Viewer: reference/viewer.md
  - Architecture: architecture.md
  - Serial protocol: protocol.md
  - About: about.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            show_if_no_docstring: false
            filters: ["!^_"]
            heading_level: 2
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

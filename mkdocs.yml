site_name: octrans
site_description: Optimal control by direct transcription — trapezoidal, Hermite–Simpson and Legendre pseudospectral schemes, IPOPT and an OSQP-based SQP.
docs_dir: docs
strict: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts: concepts.md
  - Transcriptions:
      - Overview: transcriptions.md
      - Trapezoidal: transcriptions/trapezoidal.md
      - Hermite–Simpson: transcriptions/hermite-simpson.md
      - Hermite–Simpson separated: transcriptions/hermite-simpson-separated.md
      - LGR: transcriptions/lgr.md
      - LGL: transcriptions/lgl.md
      - LG: transcriptions/lg.md
  - Mesh refinement: refinement.md
  - Solvers: solvers.md
  - Speed: performance.md
  - The electrodynamic tether: tether.md
  - The long transfer: long-transfer.md
  - Pseudospectral schemes: pseudospectral.md
  - Method comparison: comparison.md
  - Parameter sweeps: sweeps.md
  - Writing a plugin: plugins.md
  - API reference: api.md

validation:
  nav:
    omitted_files: info
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      toggle:
        icon: material/brightness-4
        name: Light mode

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

extra_javascript:
  # MathJax 3 typesets the \( \) and \[ \] that arithmatex emits, no configuration needed
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [., plugins]
          options:
            docstring_style: numpy
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            filters: ["!^_"]

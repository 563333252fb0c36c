# The documentation site. Build with: .venv/bin/mkdocs build --strict
# The protocol reference under docs/reference/ is generated from spec/ by
# docs/_tools/gen_reference.py; the API pages are generated at build time by the hook
# docs/_tools/api_pages.py, for the modules that import.
site_name: groundcomm
site_description: Grounded spatial communication for robot teams
site_url: https://groundcomm.github.io/groundcomm/
repo_url: https://github.com/groundcomm/groundcomm
repo_name: groundcomm/groundcomm
docs_dir: docs
strict: true
exclude_docs: |
  _tools/
  overrides/
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  # Offline: the pages use the system's fonts (no font CDN) and the site's own mermaid
  # (docs/_tools/vendor_mermaid.py, loaded by docs/overrides/main.html).
  font: false
  custom_dir: docs/overrides
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - search.highlight
    - content.code.copy
  palette:
    scheme: default
    primary: teal

extra_css:
  - stylesheets/extra.css

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            # the docstrings' sections (Attributes:, Args:) are Google style
            docstring_style: google
            # a dataclass's fields are its API: listed with type and default even
            # when undocumented, and its signature is that of the generated __init__
            show_if_no_docstring: true
            merge_init_into_class: true
            show_labels: true
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]

hooks:
  - docs/_tools/api_pages.py
  - docs/_tools/vendor_mermaid.py
  - docs/_tools/table_breaks.py

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format

nav:
  - Home: index.md
  - "Results: the paper's claims": results/index.md
  - Guides:
      - Implement the protocol yourself: guides/implement.md
      - A complete agent in JavaScript: examples/js/README.md
      - Embed refagent in your stack: guides/embed.md
      - Reproduce the paper: guides/reproduce.md
      - Add a layout, strategy or noise model: guides/extend.md
  - Protocol reference:
      - reference/index.md
      - Normative text: reference/protocol.md
      - Label-at-meeting: reference/label_at_meeting.md
      - Location exchanger: reference/location_exchanger.md
      - Messages: reference/messages.md
      - Decision table: reference/decision-table.md
      - Parameters and timers: reference/parameters.md
      - Agent port: reference/port.md
      - Spec coverage: reference/coverage.md
      - Anchor scheme: reference/anchors.md
  # The hook appends the API pages of the modules that import.
  - API reference:
      - api/index.md

# The documentation site: .venv/bin/mkdocs build --strict -f docs/mkdocs.yml (run by .ci/run)
# or .venv/bin/mkdocs serve -f docs/mkdocs.yml. The pages are docs/pages/; the measured
# results' tables and plots in them are written by docs/results.py from docs/results/*.json.
site_name: SSAO Inspector
site_description: See, debug and measure screen-space ambient occlusion
docs_dir: pages
site_dir: ../site   # git ignores it
use_directory_urls: false

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
    - search.highlight

markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - attr_list
  - pymdownx.superfences
  - pymdownx.details

# strict: every warning fails the build, and these are warnings
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - The window: window.md
  - The command line: command-line.md
  - Files:
      - Scene files: scene-files.md
      - Frames from other renderers: frame-files.md
  - How it works:
      - The passes and the references: how-it-works.md
      - The techniques: techniques.md
  - Measured results:
      - results/index.md
      - Which ray set: results/rays.md
      - Which technique: results/techniques.md
      - Thin geometry: results/thin.md
      - A real mesh: results/bunny.md
      - Other checks: results/other-checks.md
  - Your own shader: your-shader.md
  - Adding a technique: adding-a-technique.md
  - The tests: tests.md
  - The assignment:
      - The assignment as it was handed out: assignment.md
      - Its departures, measured: assignment-results.md

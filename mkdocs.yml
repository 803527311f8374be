# The documentation site. Built by the test docs.site (cmake/docs/build_site.sh) from a copy of
# docs/ in the build folder, with the generated API pages added: build/docs-site/site/index.html.
site_name: vrl
site_description: Robot task learning by reinforcement learning in virtual space (Tsubone, Sugiyama and Wada, 2007), reproduced on simulated stand-ins
docs_dir: docs
site_dir: site
strict: true
# pages as NAME.html, so that the site opens from disk without a web server
use_directory_urls: false
theme:
  name: mkdocs
  # highlight.js comes from a CDN: left out, so that the site needs no network
  highlightjs: false
nav:
  - Home: index.md
  - Using vrl:
      - The command line: usage.md
      - Sweeps and clusters: sweeps.md
      - Live view: live-view.md
      - Networked nodes: networked.md
      - Python: python.md
      - Exit codes and run files: exit-codes.md
      - Installing: install.md
  - Results:
      - Table 1: results.md
      - The calibration map: calibration/map.md
      - Performance: performance.md
      - Reading the paper: paper-notes.md
  - Hardware:
      - Bringing your own hardware: hardware.md
      - Safety: safety.md
      - The network protocol: protocol.md
  - Reference:
      - C++ and Python API: api/index.md
      - Python API: api/python.md
      - Source layout and tests: layout.md

# pre-commit (https://pre-commit.com) hook definitions: RDDL repositories
# can run rddl-check on every commit (docs/rddl-check-json.md).
- id: rddl-check
  name: rddl-check
  description: Check RDDL, PPDDL and NDR rule files (every folder as a set).
  entry: rddl-check
  args: ["--format", "short", "."]
  language: rust
  files: \.(rddl|pddl|ppddl|rules)$
  # Each folder is checked as a set (a domain with its instances), so the
  # whole tree is checked once rather than the changed files alone.
  pass_filenames: false

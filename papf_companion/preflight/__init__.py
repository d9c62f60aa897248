"""`papf-companion preflight`: is the autopilot set up for guided operation on a boat?

`checks` (pure: observations -> findings), `session` (the link: gather the observations),
`command` (the CLI subcommand).
"""

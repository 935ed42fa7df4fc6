"""An example seacd-drake plugin, installed as a package of its own.

It registers, through entry points (see its ``pyproject.toml``):

- strategy ``skyhook``: Karnopp's on/off skyhook law
  (:mod:`seacd_plugin_example.skyhook`);
- damper law ``eddy-current``: an eddy-current brake whose command is the
  air-gap field (:mod:`seacd_plugin_example.eddy_current`);
- scenario ``eddy``: the ideal scenario with that damper
  (:mod:`seacd_plugin_example.scenario`).
"""

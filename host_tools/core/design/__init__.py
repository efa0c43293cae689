"""Design: from a configuration to the controller's numbers.

``gpc`` discretises the plant and computes the GPC matrices; ``model`` applies them to a
configuration; ``pack`` lays a design out for the float64 reference; ``quantize`` puts it
in Q formats for the firmware, with its range analysis and error bound; ``bound_check``
measures that bound by stepping both controllers.
"""

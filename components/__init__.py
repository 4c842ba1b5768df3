"""The component library of acausal, registered through the ``acausal.components`` entry points."""

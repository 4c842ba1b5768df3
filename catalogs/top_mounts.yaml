description: >
  Rubber top-mount variants, each as the multipliers of the top_mount's force
  and displacement law (the paper's x5 and x6) that its static and dynamic
  characterisation gave. The part names are this catalogue's own.
# s_F scales the force at a given deflection (a harder compound), s_x the
# deflection at a given force (a taller bush); 1.0/1.0 is the top_mount defaults.
units: {force_multiplier: '-', displacement_multiplier: '-'}
entries:
  TM-soft:     {force_multiplier: 0.6, displacement_multiplier: 1.4, compound: NR 45 ShA}
  TM-medium:   {force_multiplier: 0.8, displacement_multiplier: 1.2, compound: NR 50 ShA}
  TM-standard: {force_multiplier: 1.0, displacement_multiplier: 1.0, compound: NR 55 ShA}
  TM-firm:     {force_multiplier: 1.2, displacement_multiplier: 0.9, compound: NR 60 ShA}
  TM-hard:     {force_multiplier: 1.4, displacement_multiplier: 0.7, compound: NR 70 ShA}

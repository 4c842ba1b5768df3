description: >
  Force-velocity target band of the founding paper (Czop & Wszolek 2025, Appl. Sci.
  15, 12297), Tables 4 (rebound) and 5 (compression): target peak velocity [m/s],
  direction, and the minimum, nominal and maximum force [N] as magnitudes, gas force
  subtracted. The target band of eps_DF.
# The printed min/max columns are +-10 % of nominal, although the tolerance column and
# the text say 15 %; the band is the printed columns.
points:
  - {velocity: 0.13, direction: rebound, min: 180.0, nominal: 200.0, max: 220.0}
  - {velocity: 0.26, direction: rebound, min: 263.7, nominal: 293.0, max: 322.3}
  - {velocity: 0.39, direction: rebound, min: 336.6, nominal: 374.0, max: 411.4}
  - {velocity: 0.52, direction: rebound, min: 408.6, nominal: 454.0, max: 499.4}
  - {velocity: 1.05, direction: rebound, min: 706.5, nominal: 785.0, max: 863.5}
  - {velocity: 1.57, direction: rebound, min: 1036.8, nominal: 1152.0, max: 1267.2}
  - {velocity: 0.13, direction: compression, min: 320.4, nominal: 356.0, max: 391.6}
  - {velocity: 0.26, direction: compression, min: 513.9, nominal: 571.0, max: 628.1}
  - {velocity: 0.39, direction: compression, min: 642.6, nominal: 714.0, max: 785.4}
  - {velocity: 0.52, direction: compression, min: 751.5, nominal: 835.0, max: 918.5}
  - {velocity: 1.05, direction: compression, min: 1193.4, nominal: 1326.0, max: 1458.6}
  - {velocity: 1.57, direction: compression, min: 1667.7, nominal: 1853.0, max: 2038.3}

description: >
  Bleed discs: notched face shims, by the flow area their notches open past the
  closed stack. The areas are the paper's Table 6 set (x8, x10).
units: {area: mm2, notches: '-', notch_width: mm, thickness: mm}
entries:
  B050: {area: 0.5, notches: 1, notch_width: 1.0, thickness: 0.50}
  B060: {area: 0.6, notches: 1, notch_width: 1.2, thickness: 0.50}
  B070: {area: 0.7, notches: 1, notch_width: 1.4, thickness: 0.50}
  B090: {area: 0.9, notches: 2, notch_width: 0.9, thickness: 0.50}
  B100: {area: 1.0, notches: 2, notch_width: 1.0, thickness: 0.50}
  B120: {area: 1.2, notches: 2, notch_width: 1.2, thickness: 0.50}
  B150: {area: 1.5, notches: 3, notch_width: 1.0, thickness: 0.50}
  B180: {area: 1.8, notches: 3, notch_width: 1.2, thickness: 0.50}
  B210: {area: 2.1, notches: 3, notch_width: 1.4, thickness: 0.50}
  B260: {area: 2.6, notches: 4, notch_width: 1.3, thickness: 0.50}
  B310: {area: 3.1, notches: 4, notch_width: 1.55, thickness: 0.50}
  B370: {area: 3.7, notches: 4, notch_width: 1.85, thickness: 0.50}
  B450: {area: 4.5, notches: 6, notch_width: 1.5, thickness: 0.50}

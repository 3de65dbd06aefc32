"""Multi-run studies over the scenarios: ``calibration_run`` (Gattringer et al. 2021 §4),
``insertion_envelope`` (§7.2), ``stability_table`` (every loop's limit checked by simulation),
``limit_confirmation`` (the tracking loops' integral-gain limits), ``stiff_contact_stability`` (the
arm's Ĉ/C limit) and ``pressing_identification`` (Lange et al. eqs. 18, 22 on the arm)."""

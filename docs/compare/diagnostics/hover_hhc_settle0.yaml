# README "Beyond the paper", HHC: docs/compare/hover.yaml with the HHC measuring right after each
# update (no settle revolution, as in round 2), to show where the slower HHC of this round
# comes from. Kept out of docs/compare/*.yaml (the comparison set).
description: hover with the default realistic sensors, HHC without the settle revolution
duration_s: 6.67
controller_type: hhc
hhc: {settle_revs: 0}

# Main-rotor flapping as sensed on the blades and transformed to multiblade
# coordinates (the paper's Eq. 1, here for any N).
std_msgs/Header header   # stamp = simulation time of step k
uint64 step              # simulator step index k
float64 azimuth          # reference blade (blade 1) azimuth psi_1 [rad], wrapped to [0, 2 pi)
float64 omega            # rotor speed Omega [rad/s]
uint8 n_blades           # number of blades N
float64[] blade_flap         # flap angle of blade i = 1..N [rad], psi_i = psi_1 + 2 pi (i-1)/N
float64[] blade_flap_rate    # flap rate of blade i [rad/s]
# Multiblade coordinates computed from the sensed blade angles, in the order
# beta_0, beta_1c, beta_1s, beta_2c, beta_2s, ..., and for even N the
# reactionless beta_N/2 last (N entries) [rad].
float64[] mbc
float64[] mbc_rate           # time derivatives of mbc, same order [rad/s]

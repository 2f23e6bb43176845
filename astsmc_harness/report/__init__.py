"""The report layer: ``astsmc paper`` (:mod:`.paper`, with the robot section
:mod:`.robot_section`), ``astsmc demo`` (:mod:`.demo`), the scenario outcomes they are written
from (:mod:`.outcomes`), the pieces of a scenario's section (:mod:`.sections`), the claims'
checks (:mod:`.claims`) and the figures (:mod:`.figures`). It builds on the core and the
studies (the surface dynamics of 5.1); nothing below imports it."""

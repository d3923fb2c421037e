-- scripts/up_up.lua - the paper's Up-Up case (section 4, fig. 6): both
-- edges bent into upward arcs, a developable near-cylinder.  Parameters as
-- in scripts/down_up.lua (share/lcem/paper.lua).
require("lcem.paper").run("up_up")

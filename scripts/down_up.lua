-- scripts/down_up.lua - the paper's Down-Up case (section 4, fig. 7): the
-- left edge bent into a downward arc, the right into an upward one, forcing
-- a saddle.  Every open choice is a parameter: `lcem run scripts/down_up.lua
-- --set model=frozen --set cells=100x40`; the parameters and their docs are
-- declared in share/lcem/paper.lua (M.declare).
require("lcem.paper").run("down_up")

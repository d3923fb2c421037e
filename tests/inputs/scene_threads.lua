-- expect: scene_threads.lua:4: lcem.scene: 'threads' = 100 is out of range [0, 64] (assembly threads; 0 = one per core)
local lcem = require "lcem"
-- the scene's options share the plugins' validator: key, value, range and doc
local scene = lcem.scene { cells = {4, 2}, threads = 100, terms = { lcem.term("testterm", {}) } }

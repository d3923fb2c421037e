-- expect: unknown_scene_key.lua:4: lcem.scene: unknown key 'sise'
local lcem = require "lcem"

local scene = lcem.scene { sise = {1, 2}, terms = { lcem.term("testterm", {}) } }

# hallway: a long office corridor with doors on both sides that turns left at its far end, like
# the hall flights of the AR.Drone obstacle-avoidance evaluation. Corridor A runs east along x
# (0..16 m, 2.2 m wide); at its east end corridor B turns north (x 13.8..16, y 2.2..10).
# Dim light = only every other ceiling light on, at a fraction of its power, plus exit signs.
# World: x east, y north, z up, metres. Format: config/scenes/README.md.
name: hallway
description: long corridor with doors, notice boards and a corner
default_flight: corridor-corner

materials:
  vinyl:        {texture: tiles, albedo: 0.35, contrast: 0.45, tile: 0.8, seed: 101}
  wall-paint:   {texture: paint, albedo: 0.62, contrast: 0.14, tile: 2.0, seed: 102}
  dado-paint:   {texture: paint, albedo: 0.38, contrast: 0.20, tile: 1.5, seed: 103}
  ceiling:      {texture: ceiling, albedo: 0.78, contrast: 0.30, tile: 1.2, seed: 104}
  light-panel:  {texture: ceiling, albedo: 0.90, contrast: 0.10, tile: 0.6, seed: 105}
  skirting:     {texture: wood, albedo: 0.25, contrast: 0.30, tile: 1.0, seed: 106}
  door-a:       {texture: door, albedo: 0.40, contrast: 1.0, mapping: fit, seed: 111}
  door-b:       {texture: door, albedo: 0.32, contrast: 1.0, mapping: fit, seed: 112}
  door-c:       {texture: door, albedo: 0.46, contrast: 1.0, mapping: fit, seed: 113}
  door-frame:   {texture: metal, albedo: 0.45, contrast: 0.35, tile: 1.0, seed: 114}
  notice-1:     {texture: poster, albedo: 0.66, contrast: 1.0, mapping: fit, seed: 121}
  notice-2:     {texture: poster, albedo: 0.60, contrast: 1.0, mapping: fit, seed: 122}
  notice-3:     {texture: poster, albedo: 0.70, contrast: 1.0, mapping: fit, seed: 123}
  notice-4:     {texture: poster, albedo: 0.64, contrast: 1.0, mapping: fit, seed: 124}
  notice-5:     {texture: poster, albedo: 0.58, contrast: 1.0, mapping: fit, seed: 125}
  notice-6:     {texture: poster, albedo: 0.68, contrast: 1.0, mapping: fit, seed: 126}
  cork:         {texture: carpet, albedo: 0.45, contrast: 0.6, tile: 0.6, seed: 127}
  page-1:       {texture: paper, albedo: 0.80, contrast: 1.0, mapping: fit, seed: 131, resolution: 256}
  page-2:       {texture: paper, albedo: 0.75, contrast: 1.0, mapping: fit, seed: 132, resolution: 256}
  page-3:       {texture: paper, albedo: 0.85, contrast: 1.0, mapping: fit, seed: 133, resolution: 256}
  metal:        {texture: metal, albedo: 0.50, contrast: 0.45, tile: 0.5, seed: 141}
  radiator:     {texture: curtain, albedo: 0.70, contrast: 0.5, tile: [0.35, 1.0], seed: 142}
  red-paint:    {texture: plain, albedo: 0.25, contrast: 0.3, tile: 0.5, seed: 143}
  bench-wood:   {texture: wood, albedo: 0.40, contrast: 0.5, tile: 1.0, seed: 144}
  exit-sign:    {texture: poster, albedo: 0.50, contrast: 1.0, mapping: fit, seed: 145, resolution: 256}
  bin:          {texture: metal, albedo: 0.30, contrast: 0.4, tile: 0.3, seed: 146, resolution: 256}

templates:
  # A door in a wall of normal +y (it sits on the wall at y = 0, facing north); 0.95 x 2.1 m.
  door-north:
    type: door
    parts:
      - box: {centre: [0, 0.015, 1.05], size: [0.95, 0.03, 2.1]}
        material: door-frame
        faces: {+y: door-a}
      - box: {centre: [-0.51, 0.03, 1.08], size: [0.07, 0.06, 2.16]}
        material: door-frame
      - box: {centre: [0.51, 0.03, 1.08], size: [0.07, 0.06, 2.16]}
        material: door-frame
      - box: {centre: [0, 0.03, 2.17], size: [1.09, 0.06, 0.07]}
        material: door-frame
  door-north-b:
    type: door
    parts:
      - box: {centre: [0, 0.015, 1.05], size: [0.95, 0.03, 2.1]}
        material: door-frame
        faces: {+y: door-b}
      - box: {centre: [-0.51, 0.03, 1.08], size: [0.07, 0.06, 2.16]}
        material: door-frame
      - box: {centre: [0.51, 0.03, 1.08], size: [0.07, 0.06, 2.16]}
        material: door-frame
      - box: {centre: [0, 0.03, 2.17], size: [1.09, 0.06, 0.07]}
        material: door-frame
  door-north-c:
    type: door
    parts:
      - box: {centre: [0, 0.015, 1.05], size: [0.95, 0.03, 2.1]}
        material: door-frame
        faces: {+y: door-c}
      - box: {centre: [-0.51, 0.03, 1.08], size: [0.07, 0.06, 2.16]}
        material: door-frame
      - box: {centre: [0.51, 0.03, 1.08], size: [0.07, 0.06, 2.16]}
        material: door-frame
      - box: {centre: [0, 0.03, 2.17], size: [1.09, 0.06, 0.07]}
        material: door-frame
  radiator:
    type: radiator
    parts:
      - box: {centre: [0, 0.06, 0.45], size: [1.0, 0.08, 0.6]}
        material: metal
        faces: {+y: radiator}
  notice-board:
    type: notice-board
    parts:
      - box: {centre: [0, 0.015, 1.45], size: [1.2, 0.03, 0.9]}
        material: metal
        faces: {+y: cork}
      - box: {centre: [-0.3, 0.032, 1.55], size: [0.21, 0.004, 0.297]}
        material: page-1
      - box: {centre: [0.05, 0.032, 1.6], size: [0.297, 0.004, 0.21]}
        material: page-2
      - box: {centre: [0.35, 0.032, 1.35], size: [0.21, 0.004, 0.297]}
        material: page-3
      - box: {centre: [-0.2, 0.032, 1.2], size: [0.297, 0.004, 0.21]}
        material: notice-5

objects:
  # --- structure --------------------------------------------------------------------------
  - {name: floor, type: floor, parts: [{box: {min: [-0.2, -0.2, -0.2], max: [16.2, 10.2, 0]}, material: vinyl}]}
  - {name: ceiling, type: ceiling, parts: [{box: {min: [-0.2, -0.2, 2.8], max: [16.2, 10.2, 3.0]}, material: ceiling}]}
  - {name: wall-south, type: wall, parts: [{box: {min: [-0.2, -0.2, 0], max: [16.2, 0, 2.8]}, material: wall-paint}]}
  - {name: wall-west, type: wall, parts: [{box: {min: [-0.2, 0, 0], max: [0, 2.2, 2.8]}, material: wall-paint}]}
  - {name: wall-end, type: wall, parts: [{box: {min: [16, 0, 0], max: [16.2, 10.2, 2.8]}, material: wall-paint}]}
  - {name: wall-north-a, type: wall, parts: [{box: {min: [0, 2.2, 0], max: [13.8, 2.4, 2.8]}, material: wall-paint}]}
  - {name: wall-west-b, type: wall, parts: [{box: {min: [13.6, 2.4, 0], max: [13.8, 10.0, 2.8]}, material: wall-paint}]}
  - {name: wall-north-b, type: wall, parts: [{box: {min: [13.6, 10.0, 0], max: [16.2, 10.2, 2.8]}, material: wall-paint}]}
  # A darker dado band below 1 m and skirting boards along corridor A.
  - name: dado
    type: dado
    obstacle: false
    parts:
      - box: {min: [0, 0, 0.1], max: [16, 0.01, 1.0]}
        material: dado-paint
      - box: {min: [0, 2.19, 0.1], max: [13.8, 2.2, 1.0]}
        material: dado-paint
      - box: {min: [15.99, 0, 0.1], max: [16, 10, 1.0]}
        material: dado-paint
      - box: {min: [13.8, 2.2, 0.1], max: [13.81, 10, 1.0]}
        material: dado-paint
      - box: {min: [0, 0, 0], max: [16, 0.015, 0.1]}
        material: skirting
      - box: {min: [0, 2.185, 0], max: [13.8, 2.2, 0.1]}
        material: skirting
      - box: {min: [15.985, 0, 0], max: [16, 10, 0.1]}
        material: skirting
      - box: {min: [13.8, 2.2, 0], max: [13.815, 10, 0.1]}
        material: skirting

  # --- doors: south side faces north (yaw 0), north side faces south (yaw 180) -------------
  - {name: door-s1, template: door-north, position: [2.0, 0, 0]}
  - {name: door-s2, template: door-north-b, position: [5.2, 0, 0]}
  - {name: door-s3, template: door-north-c, position: [8.4, 0, 0]}
  - {name: door-s4, template: door-north, position: [11.6, 0, 0]}
  - {name: door-n1, template: door-north-c, position: [3.6, 2.2, 0], yaw: 180}
  - {name: door-n2, template: door-north, position: [6.8, 2.2, 0], yaw: 180}
  - {name: door-n3, template: door-north-b, position: [10.0, 2.2, 0], yaw: 180}
  - {name: door-b1, template: door-north-c, position: [13.8, 5.0, 0], yaw: -90}
  - {name: door-b2, template: door-north, position: [16.0, 7.5, 0], yaw: 90}

  # --- notice boards, posters, radiators, bench, extinguisher, bin --------------------------
  - {name: board-s1, template: notice-board, position: [3.6, 0, 0]}
  - {name: board-n1, template: notice-board, position: [8.4, 2.2, 0], yaw: 180}
  - {name: board-end, template: notice-board, position: [16.0, 1.1, 0], yaw: 90}
  - name: posters
    type: poster
    parts:
      - box: {centre: [6.8, 0.01, 1.55], size: [0.6, 0.02, 0.85]}
        material: notice-1
      - box: {centre: [10.0, 0.01, 1.55], size: [0.85, 0.02, 0.6]}
        material: notice-2
      - box: {centre: [5.2, 2.19, 1.6], size: [0.6, 0.02, 0.85]}
        material: notice-3
      - box: {centre: [12.0, 2.19, 1.55], size: [0.7, 0.02, 1.0]}
        material: notice-4
      - box: {centre: [15.99, 4.2, 1.55], size: [0.02, 0.7, 0.95]}
        material: notice-6
      - box: {centre: [0.01, 1.1, 1.55], size: [0.02, 0.9, 1.2]}
        material: notice-5
  - {name: radiator-s1, template: radiator, position: [9.9, 0, 0]}
  - {name: radiator-n1, template: radiator, position: [1.6, 2.2, 0], yaw: 180}
  - {name: radiator-n2, template: radiator, position: [12.0, 2.2, 0], yaw: 180}
  - name: bench
    type: bench
    parts:
      - box: {centre: [7.5, 1.95, 0.45], size: [1.4, 0.4, 0.05]}
        material: bench-wood
      - box: {centre: [6.9, 1.95, 0.215], size: [0.05, 0.36, 0.43]}
        material: metal
      - box: {centre: [8.1, 1.95, 0.215], size: [0.05, 0.36, 0.43]}
        material: metal
  - name: extinguisher
    type: extinguisher
    parts:
      - cylinder: {base: [13.3, 0.1, 0.25], radius: 0.08, height: 0.5, sides: 12}
        material: red-paint
      - cylinder: {base: [13.3, 0.1, 0.75], radius: 0.02, height: 0.08, sides: 6}
        material: metal
  - name: bin
    type: bin
    parts:
      - cylinder: {base: [15.65, 0.35, 0], radius: 0.18, height: 0.6, sides: 16}
        material: bin
  - name: exit-signs
    type: sign
    obstacle: false
    parts:
      - box: {centre: [15.99, 1.1, 2.45], size: [0.02, 0.4, 0.2]}
        material: exit-sign
      - box: {centre: [0.01, 1.1, 2.45], size: [0.02, 0.4, 0.2]}
        material: exit-sign
  - name: ceiling-lights
    type: lamp
    obstacle: false
    parts:
      - {box: {centre: [1.5, 1.1, 2.79], size: [1.2, 0.3, 0.02]}, material: light-panel}
      - {box: {centre: [4.5, 1.1, 2.79], size: [1.2, 0.3, 0.02]}, material: light-panel}
      - {box: {centre: [7.5, 1.1, 2.79], size: [1.2, 0.3, 0.02]}, material: light-panel}
      - {box: {centre: [10.5, 1.1, 2.79], size: [1.2, 0.3, 0.02]}, material: light-panel}
      - {box: {centre: [13.5, 1.1, 2.79], size: [1.2, 0.3, 0.02]}, material: light-panel}
      - {box: {centre: [14.9, 4.5, 2.79], size: [0.3, 1.2, 0.02]}, material: light-panel}
      - {box: {centre: [14.9, 7.5, 2.79], size: [0.3, 1.2, 0.02]}, material: light-panel}

lighting:
  normal:
    ambient: 0.08
    lamps:
      - {position: [1.5, 1.1, 2.74], intensity: 0.8, direction: [0, 0, -1], exponent: 1}
      - {position: [4.5, 1.1, 2.74], intensity: 0.8, direction: [0, 0, -1], exponent: 1}
      - {position: [7.5, 1.1, 2.74], intensity: 0.8, direction: [0, 0, -1], exponent: 1}
      - {position: [10.5, 1.1, 2.74], intensity: 0.8, direction: [0, 0, -1], exponent: 1}
      - {position: [13.5, 1.1, 2.74], intensity: 0.8, direction: [0, 0, -1], exponent: 1}
      - {position: [14.9, 4.5, 2.74], intensity: 0.8, direction: [0, 0, -1], exponent: 1}
      - {position: [14.9, 7.5, 2.74], intensity: 0.8, direction: [0, 0, -1], exponent: 1}
    emissive: {light-panel: 3.0, exit-sign: 1.0}
  dim:
    ambient: 0.004
    lamps:
      - {position: [4.5, 1.1, 2.74], intensity: 0.05, direction: [0, 0, -1], exponent: 1}
      - {position: [10.5, 1.1, 2.74], intensity: 0.05, direction: [0, 0, -1], exponent: 1}
      - {position: [14.9, 7.5, 2.74], intensity: 0.05, direction: [0, 0, -1], exponent: 1}
      - {position: [15.9, 1.1, 2.4], intensity: 0.01, direction: [-1, 0, 0], exponent: 1}
    emissive: {exit-sign: 0.6}

flights:
  corridor-corner:
    description: take off in the corridor, fly east at 1 m/s towards the corner, stop 0.45 m
      from the end wall, turn left into the side corridor and fly a little way along it
    start: {position: [7.0, 1.1, 0.05], yaw: 0}
    steps:
      - takeoff: {height: 1.1, duration: 2.5}
      - hover: 1.0
      - approach: {target: wall-end, stop_distance: 0.45, speed: 1.0, accel_time: 1.5}
      - hover: 1.5
      - yaw: {by: 90, duration: 3.0}
      - hover: 0.5
      - move: {by: [1.5, 0.3, 0], speed: 0.5, phase: forward}
      - hover: 1.0
  corridor-sideways:
    description: hover in the corridor and slide left and right between the walls, then creep
      forward (a calm sequence for map initialisation)
    start: {position: [3.0, 1.1, 0.05], yaw: 0}
    steps:
      - takeoff: {height: 1.2, duration: 2.5}
      - hover: 1.0
      - move: {by: [0, 0.35, 0], speed: 0.25, phase: sideways}
      - move: {by: [0, -0.7, 0], speed: 0.25, phase: sideways}
      - move: {by: [0, 0.35, 0], speed: 0.25, phase: sideways}
      - move: {by: [2.0, 0, 0], speed: 0.5, phase: forward}
      - hover: 1.0

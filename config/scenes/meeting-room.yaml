# meeting-room: a small meeting room like the one of the improved-PTAM obstacle-warning paper:
# about 8 x 6 x 3 m, a long table with chairs round it, desks with books and monitors along the
# south wall, a bookshelf, closed curtains along the north wall (the windows behind them), a
# whiteboard, posters and a door. Dim light = ceiling lights off, curtains closed: only a desk lamp,
# a monitor and the daylight leaking through the curtains.
# World: x east (0..8), y north (0..6), z up (0..3), metres. Format: config/scenes/README.md.
name: meeting-room
description: small meeting room with a long table and chairs, desks with books, curtains closed
default_flight: approach-chairs

materials:
  carpet:        {texture: carpet, albedo: 0.22, contrast: 0.55, tile: 1.0, seed: 1}
  wall-paint:    {texture: paint, albedo: 0.68, contrast: 0.14, tile: 2.0, seed: 2}
  ceiling-tiles: {texture: ceiling, albedo: 0.80, contrast: 0.30, tile: 1.2, seed: 3}
  light-panel:   {texture: ceiling, albedo: 0.90, contrast: 0.10, tile: 0.6, seed: 4}
  table-wood:    {texture: wood, albedo: 0.36, contrast: 0.55, tile: 1.2, seed: 5}
  desk-wood:     {texture: wood, albedo: 0.50, contrast: 0.45, tile: 1.0, seed: 6}
  skirting:      {texture: wood, albedo: 0.30, contrast: 0.35, tile: 1.0, seed: 7}
  chair-fabric:  {texture: fabric, albedo: 0.16, contrast: 0.60, tile: 0.5, seed: 8}
  chair-fabric-2: {texture: fabric, albedo: 0.30, contrast: 0.50, tile: 0.5, seed: 18}
  metal:         {texture: metal, albedo: 0.50, contrast: 0.45, tile: 0.5, seed: 9}
  black-plastic: {texture: plain, albedo: 0.05, contrast: 0.40, tile: 0.5, seed: 10}
  curtain:       {texture: curtain, albedo: 0.34, contrast: 0.55, tile: [1.4, 2.7], seed: 11}
  whiteboard:    {texture: whiteboard, albedo: 0.80, contrast: 1.0, mapping: fit, seed: 12}
  door:          {texture: door, albedo: 0.42, contrast: 1.0, mapping: fit, seed: 13}
  door-frame:    {texture: paint, albedo: 0.55, contrast: 0.25, tile: 1.0, seed: 14}
  poster-1:      {texture: poster, albedo: 0.65, contrast: 1.0, mapping: fit, seed: 21}
  poster-2:      {texture: poster, albedo: 0.60, contrast: 1.0, mapping: fit, seed: 22}
  poster-3:      {texture: poster, albedo: 0.70, contrast: 1.0, mapping: fit, seed: 23}
  poster-4:      {texture: poster, albedo: 0.62, contrast: 1.0, mapping: fit, seed: 24}
  poster-5:      {texture: poster, albedo: 0.58, contrast: 1.0, mapping: fit, seed: 25}
  book-1:        {texture: paper, albedo: 0.45, contrast: 1.0, mapping: fit, seed: 31, resolution: 256}
  book-2:        {texture: paper, albedo: 0.55, contrast: 1.0, mapping: fit, seed: 32, resolution: 256}
  book-3:        {texture: paper, albedo: 0.35, contrast: 1.0, mapping: fit, seed: 33, resolution: 256}
  book-4:        {texture: paper, albedo: 0.60, contrast: 1.0, mapping: fit, seed: 34, resolution: 256}
  paper-sheet:   {texture: paper, albedo: 0.80, contrast: 1.0, mapping: fit, seed: 35, resolution: 256}
  pages:         {texture: fabric, albedo: 0.75, contrast: 0.25, tile: 0.1, seed: 36, resolution: 128}
  spines-1:      {texture: spines, albedo: 0.45, contrast: 1.0, mapping: fit, seed: 41}
  spines-2:      {texture: spines, albedo: 0.45, contrast: 1.0, mapping: fit, seed: 42}
  spines-3:      {texture: spines, albedo: 0.45, contrast: 1.0, mapping: fit, seed: 43}
  spines-4:      {texture: spines, albedo: 0.45, contrast: 1.0, mapping: fit, seed: 44}
  spines-5:      {texture: spines, albedo: 0.45, contrast: 1.0, mapping: fit, seed: 45}
  spines-desk:   {texture: spines, albedo: 0.45, contrast: 1.0, mapping: fit, seed: 46}
  shelf-wood:    {texture: wood, albedo: 0.40, contrast: 0.45, tile: 1.0, seed: 47}
  screen:        {texture: screen, albedo: 0.30, contrast: 1.0, mapping: fit, seed: 51}
  lamp-shade:    {texture: fabric, albedo: 0.85, contrast: 0.15, tile: 0.3, seed: 52, resolution: 128}
  plant-pot:     {texture: concrete, albedo: 0.35, contrast: 0.5, tile: 0.5, seed: 53, resolution: 256}
  leaves:        {texture: fabric, albedo: 0.12, contrast: 0.9, tile: 0.15, seed: 54, resolution: 256}

room:
  min: [0, 0, 0]
  max: [8, 6, 3]
  wall_thickness: 0.2
  floor: carpet
  ceiling: ceiling-tiles
  walls: wall-paint

templates:
  # A meeting chair facing +x: fabric seat and back, four metal legs.
  chair:
    type: chair
    parts:
      - box: {centre: [0, 0, 0.46], size: [0.46, 0.46, 0.07]}
        material: chair-fabric
      - box: {centre: [-0.21, 0, 0.78], size: [0.05, 0.44, 0.45]}
        material: chair-fabric
      - cylinder: {base: [-0.22, 0.15, 0.42], radius: 0.012, height: 0.16, sides: 6}
        material: metal
      - cylinder: {base: [-0.22, -0.15, 0.42], radius: 0.012, height: 0.16, sides: 6}
        material: metal
      - cylinder: {base: [0.19, 0.19, 0], radius: 0.013, height: 0.425, sides: 8}
        material: metal
      - cylinder: {base: [0.19, -0.19, 0], radius: 0.013, height: 0.425, sides: 8}
        material: metal
      - cylinder: {base: [-0.19, 0.19, 0], radius: 0.013, height: 0.425, sides: 8}
        material: metal
      - cylinder: {base: [-0.19, -0.19, 0], radius: 0.013, height: 0.425, sides: 8}
        material: metal
  # The same chair in a lighter fabric.
  chair-light:
    type: chair
    parts:
      - box: {centre: [0, 0, 0.46], size: [0.46, 0.46, 0.07]}
        material: chair-fabric-2
      - box: {centre: [-0.21, 0, 0.78], size: [0.05, 0.44, 0.45]}
        material: chair-fabric-2
      - cylinder: {base: [-0.22, 0.15, 0.42], radius: 0.012, height: 0.16, sides: 6}
        material: metal
      - cylinder: {base: [-0.22, -0.15, 0.42], radius: 0.012, height: 0.16, sides: 6}
        material: metal
      - cylinder: {base: [0.19, 0.19, 0], radius: 0.013, height: 0.425, sides: 8}
        material: metal
      - cylinder: {base: [0.19, -0.19, 0], radius: 0.013, height: 0.425, sides: 8}
        material: metal
      - cylinder: {base: [-0.19, 0.19, 0], radius: 0.013, height: 0.425, sides: 8}
        material: metal
      - cylinder: {base: [-0.19, -0.19, 0], radius: 0.013, height: 0.425, sides: 8}
        material: metal
  # A desk 1.6 x 0.75 m, its back (-y) against a wall; origin at the middle of its floor print.
  desk:
    type: desk
    parts:
      - box: {centre: [0, 0, 0.725], size: [1.6, 0.75, 0.03]}
        material: desk-wood
      - box: {centre: [-0.78, 0, 0.355], size: [0.03, 0.72, 0.71]}
        material: desk-wood
      - box: {centre: [0.78, 0, 0.355], size: [0.03, 0.72, 0.71]}
        material: desk-wood
      - box: {centre: [0, -0.33, 0.45], size: [1.53, 0.02, 0.5]}
        material: desk-wood
  # A flat monitor facing +y on a round foot.
  monitor:
    type: monitor
    parts:
      - cylinder: {base: [0, 0, 0], radius: 0.1, height: 0.015, sides: 12}
        material: black-plastic
      - box: {centre: [0, -0.02, 0.1], size: [0.05, 0.03, 0.18]}
        material: black-plastic
      - box: {centre: [0, 0, 0.36], size: [0.56, 0.04, 0.34]}
        material: black-plastic
        faces: {+y: screen}

objects:
  # --- the long table and its chairs --------------------------------------------------------
  - name: table
    type: table
    parts:
      - box: {centre: [5.6, 3.0, 0.735], size: [3.2, 1.4, 0.05]}
        material: table-wood
      - box: {centre: [4.15, 2.45, 0.355], size: [0.08, 0.08, 0.71]}
        material: metal
      - box: {centre: [4.15, 3.55, 0.355], size: [0.08, 0.08, 0.71]}
        material: metal
      - box: {centre: [7.05, 2.45, 0.355], size: [0.08, 0.08, 0.71]}
        material: metal
      - box: {centre: [7.05, 3.55, 0.355], size: [0.08, 0.08, 0.71]}
        material: metal
      - box: {centre: [5.6, 3.0, 0.62], size: [2.9, 0.04, 0.18]}
        material: metal
  - name: chair-end-west
    template: chair
    position: [3.62, 3.0, 0]
    yaw: 0
  - {name: chair-south-1, template: chair, position: [4.45, 1.95, 0], yaw: 92}
  - {name: chair-south-2, template: chair-light, position: [5.22, 1.90, 0], yaw: 84}
  - {name: chair-south-3, template: chair, position: [6.02, 1.97, 0], yaw: 90}
  - {name: chair-south-4, template: chair-light, position: [6.80, 1.86, 0], yaw: 97}
  - {name: chair-north-1, template: chair-light, position: [4.42, 4.05, 0], yaw: -88}
  - {name: chair-north-2, template: chair, position: [5.25, 4.12, 0], yaw: -95}
  - {name: chair-north-3, template: chair-light, position: [6.00, 4.03, 0], yaw: -90}
  - {name: chair-north-4, template: chair, position: [6.82, 4.08, 0], yaw: -84}
  - {name: chair-end-east, template: chair, position: [7.58, 3.02, 0], yaw: 180}
  # Things on the table.
  - name: papers
    type: papers
    parts:
      - box: {centre: [4.6, 2.7, 0.761], size: [0.297, 0.21, 0.002], yaw: 8}
        material: paper-sheet
      - box: {centre: [5.3, 3.35, 0.761], size: [0.297, 0.21, 0.002], yaw: -12}
        material: book-2
      - box: {centre: [6.4, 2.62, 0.761], size: [0.297, 0.21, 0.002], yaw: 95}
        material: paper-sheet
  - name: laptop
    type: laptop
    parts:
      - box: {centre: [4.75, 3.3, 0.77], size: [0.24, 0.33, 0.02], yaw: 0}
        material: metal
      - box: {centre: [4.87, 3.3, 0.89], size: [0.012, 0.33, 0.22], yaw: 0}
        material: black-plastic
        faces: {-x: screen}
  - name: bottles
    type: bottle
    parts:
      - cylinder: {base: [5.05, 2.55, 0.76], radius: 0.035, height: 0.22, sides: 10}
        material: metal
      - cylinder: {base: [6.7, 3.4, 0.76], radius: 0.035, height: 0.22, sides: 10}
        material: metal
  - name: conference-phone
    type: phone
    parts:
      - cylinder: {base: [5.9, 3.0, 0.76], radius: 0.12, height: 0.04, sides: 16}
        material: black-plastic

  # --- desks along the south wall ------------------------------------------------------------
  - {name: desk-1, template: desk, position: [1.3, 0.375, 0]}
  - {name: desk-2, template: desk, position: [3.2, 0.375, 0]}
  - {name: monitor-1, template: monitor, position: [1.5, 0.25, 0.74]}
  - {name: monitor-2, template: monitor, position: [3.4, 0.22, 0.74]}
  - name: books-desk-1
    type: books
    parts:
      # a stack of three books
      - box: {centre: [0.75, 0.45, 0.757], size: [0.24, 0.17, 0.035], yaw: 5}
        material: pages
        faces: {top: book-1}
      - box: {centre: [0.76, 0.45, 0.789], size: [0.21, 0.15, 0.03], yaw: -7}
        material: pages
        faces: {top: book-2}
      - box: {centre: [0.75, 0.46, 0.818], size: [0.2, 0.14, 0.028], yaw: 14}
        material: pages
        faces: {top: book-3}
      # a standing row of books, spines to the room
      - box: {centre: [2.0, 0.14, 0.865], size: [0.36, 0.2, 0.25]}
        material: pages
        faces: {+y: spines-desk}
  - name: books-desk-2
    type: books
    parts:
      - box: {centre: [2.7, 0.5, 0.757], size: [0.3, 0.21, 0.035], yaw: -20}
        material: pages
        faces: {top: book-4}
      - box: {centre: [3.85, 0.45, 0.752], size: [0.297, 0.21, 0.025], yaw: 30}
        material: pages
        faces: {top: paper-sheet}
  - name: desk-lamp
    type: lamp
    parts:
      - cylinder: {base: [0.95, 0.25, 0.74], radius: 0.07, height: 0.02, sides: 12}
        material: metal
      - cylinder: {base: [0.95, 0.25, 0.76], radius: 0.01, height: 0.32, sides: 6}
        material: metal
      - cylinder: {base: [0.95, 0.25, 1.06], radius: 0.1, height: 0.14, sides: 16}
        material: lamp-shade
  - name: office-chair
    template: chair-light
    position: [4.4, 0.75, 0]
    yaw: -125

  # --- bookshelf against the north wall, at the west end -----------------------------------
  - name: bookshelf
    type: bookshelf
    parts:
      - box: {centre: [0.31, 5.82, 0.95], size: [0.02, 0.35, 1.9]}
        material: shelf-wood
      - box: {centre: [1.49, 5.82, 0.95], size: [0.02, 0.35, 1.9]}
        material: shelf-wood
      - box: {centre: [0.9, 5.99, 0.95], size: [1.16, 0.01, 1.9]}
        material: shelf-wood
      - box: {centre: [0.9, 5.82, 0.03], size: [1.16, 0.35, 0.06]}
        material: shelf-wood
      - box: {centre: [0.9, 5.82, 0.41], size: [1.16, 0.35, 0.02]}
        material: shelf-wood
      - box: {centre: [0.9, 5.82, 0.79], size: [1.16, 0.35, 0.02]}
        material: shelf-wood
      - box: {centre: [0.9, 5.82, 1.17], size: [1.16, 0.35, 0.02]}
        material: shelf-wood
      - box: {centre: [0.9, 5.82, 1.55], size: [1.16, 0.35, 0.02]}
        material: shelf-wood
      - box: {centre: [0.9, 5.82, 1.89], size: [1.2, 0.35, 0.02]}
        material: shelf-wood
      - box: {centre: [0.9, 5.85, 0.23], size: [1.16, 0.26, 0.34]}
        material: pages
        faces: {-y: spines-1}
      - box: {centre: [0.9, 5.85, 0.61], size: [1.16, 0.26, 0.34]}
        material: pages
        faces: {-y: spines-2}
      - box: {centre: [0.9, 5.85, 0.99], size: [1.16, 0.26, 0.34]}
        material: pages
        faces: {-y: spines-3}
      - box: {centre: [0.9, 5.85, 1.37], size: [1.16, 0.26, 0.34]}
        material: pages
        faces: {-y: spines-4}
      - box: {centre: [0.9, 5.85, 1.72], size: [1.16, 0.26, 0.3]}
        material: pages
        faces: {-y: spines-5}
  - name: plant
    type: plant
    parts:
      - cylinder: {base: [1.95, 5.6, 0], radius: 0.2, height: 0.45, sides: 20}
        material: plant-pot
      - cylinder: {base: [1.95, 5.6, 0.45], radius: 0.3, height: 0.7, sides: 14}
        material: leaves

  # --- walls: curtains, whiteboard, posters, door, skirting --------------------------------
  - name: curtains
    type: curtain
    parts:
      - box: {centre: [5.0, 5.93, 1.43], size: [5.6, 0.1, 2.76]}
        material: curtain
      - box: {centre: [5.0, 5.96, 2.86], size: [5.8, 0.05, 0.04]}
        material: metal
  - name: whiteboard
    type: whiteboard
    parts:
      - box: {centre: [7.985, 3.0, 1.45], size: [0.03, 2.0, 1.1]}
        material: metal
        faces: {-x: whiteboard}
      - box: {centre: [7.96, 3.0, 0.88], size: [0.06, 1.6, 0.03]}
        material: metal
  - name: poster-east
    type: poster
    parts:
      - box: {centre: [7.99, 5.0, 1.6], size: [0.02, 0.7, 0.95]}
        material: poster-4
  - name: poster-south-1
    type: poster
    parts:
      - box: {centre: [1.3, 0.01, 1.65], size: [0.6, 0.02, 0.85]}
        material: poster-1
  - name: poster-south-2
    type: poster
    parts:
      - box: {centre: [3.2, 0.01, 1.7], size: [0.85, 0.02, 0.6]}
        material: poster-2
  - name: poster-south-3
    type: poster
    parts:
      - box: {centre: [6.2, 0.01, 1.6], size: [0.7, 0.02, 1.0]}
        material: poster-5
  - name: poster-west
    type: poster
    parts:
      - box: {centre: [0.01, 1.8, 1.6], size: [0.02, 0.65, 0.9]}
        material: poster-3
  - name: door
    type: door
    parts:
      - box: {centre: [0.02, 4.85, 1.05], size: [0.04, 0.9, 2.1]}
        material: door-frame
        faces: {+x: door}
      - box: {centre: [0.03, 4.36, 1.08], size: [0.06, 0.08, 2.16]}
        material: door-frame
      - box: {centre: [0.03, 5.34, 1.08], size: [0.06, 0.08, 2.16]}
        material: door-frame
      - box: {centre: [0.03, 4.85, 2.18], size: [0.06, 1.06, 0.08]}
        material: door-frame
  - name: skirting
    type: skirting
    obstacle: false
    parts:
      - box: {centre: [4.0, 0.01, 0.05], size: [8.0, 0.02, 0.1]}
        material: skirting
      - box: {centre: [4.0, 5.99, 0.05], size: [8.0, 0.02, 0.1]}
        material: skirting
      - box: {centre: [0.01, 2.2, 0.05], size: [0.02, 4.4, 0.1]}
        material: skirting
      - box: {centre: [7.99, 3.0, 0.05], size: [0.02, 6.0, 0.1]}
        material: skirting
  - name: ceiling-lights
    type: lamp
    obstacle: false
    parts:
      - box: {centre: [2.0, 2.0, 2.99], size: [0.6, 0.6, 0.02]}
        material: light-panel
      - box: {centre: [2.0, 4.0, 2.99], size: [0.6, 0.6, 0.02]}
        material: light-panel
      - box: {centre: [4.5, 2.0, 2.99], size: [0.6, 0.6, 0.02]}
        material: light-panel
      - box: {centre: [4.5, 4.0, 2.99], size: [0.6, 0.6, 0.02]}
        material: light-panel
      - box: {centre: [7.0, 2.0, 2.99], size: [0.6, 0.6, 0.02]}
        material: light-panel
      - box: {centre: [7.0, 4.0, 2.99], size: [0.6, 0.6, 0.02]}
        material: light-panel

lighting:
  normal:
    ambient: 0.10
    lamps:
      - {position: [2.0, 2.0, 2.94], intensity: 1.0, direction: [0, 0, -1], exponent: 1}
      - {position: [2.0, 4.0, 2.94], intensity: 1.0, direction: [0, 0, -1], exponent: 1}
      - {position: [4.5, 2.0, 2.94], intensity: 1.0, direction: [0, 0, -1], exponent: 1}
      - {position: [4.5, 4.0, 2.94], intensity: 1.0, direction: [0, 0, -1], exponent: 1}
      - {position: [7.0, 2.0, 2.94], intensity: 1.0, direction: [0, 0, -1], exponent: 1}
      - {position: [7.0, 4.0, 2.94], intensity: 1.0, direction: [0, 0, -1], exponent: 1}
    emissive: {light-panel: 3.0, screen: 0.6}
  dim:
    ambient: 0.0055
    lamps:
      # desk lamp, a monitor's glow, daylight leaking through the curtains
      - {position: [0.95, 0.25, 1.04], intensity: 0.055, direction: [0, 0, -1], exponent: 2, radius: 0.05}
      - {position: [1.5, 0.45, 1.1], intensity: 0.004, direction: [0, 1, 0], exponent: 1}
      - {position: [3.0, 5.75, 1.6], intensity: 0.018, direction: [0, -1, 0], exponent: 1}
      - {position: [6.5, 5.75, 1.6], intensity: 0.018, direction: [0, -1, 0], exponent: 1}
    emissive: {lamp-shade: 0.25, screen: 0.35, curtain: 0.016}

flights:
  approach-chairs:
    description: take off, hover, fly at 0.6 m/s towards the chair at the west end of the table,
      stop 0.4 m from its back, hover, yaw left, back off and slide sideways
    start: {position: [0.8, 3.0, 0.05], yaw: 0}
    steps:
      - takeoff: {height: 0.85, duration: 2.5}
      - hover: 1.0
      - approach: {target: chair-end-west, stop_distance: 0.4, speed: 0.6, accel_time: 1.0}
      - hover: 1.5
      - yaw: {by: 50, duration: 2.5}
      - hover: 0.8
      - move: {by: [-0.5, 0, 0], speed: 0.3, phase: back-off}
      - move: {by: [0, -0.8, 0], speed: 0.4, phase: sideways}
      - hover: 1.0
  pass-desks:
    description: fly close along the desks of the south wall, turn to face them and slide back
      along them
    start: {position: [0.5, 1.2, 0.05], yaw: 0}
    steps:
      - takeoff: {height: 1.0, duration: 2.5}
      - hover: 1.0
      - move: {to: [3.6, 1.2, 1.0], speed: 0.5, accel_time: 1.0, phase: pass}
      - hover: 1.0
      - yaw: {to: -90, duration: 2.5}
      - hover: 0.5
      - move: {by: [0, -2.2, 0], speed: 0.4, phase: sideways}
      - hover: 1.0
  survey:
    description: a slow survey from the door corner with sideways moves (good for map
      initialisation), yaws and a forward move
    start: {position: [1.0, 4.6, 0.05], yaw: -20}
    steps:
      - takeoff: {height: 1.2, duration: 2.5}
      - hover: 1.0
      - move: {by: [0, 0.4, 0], speed: 0.25, phase: sideways}
      - move: {by: [0, -0.8, 0], speed: 0.25, phase: sideways}
      - move: {by: [0, 0.4, 0], speed: 0.25, phase: sideways}
      - yaw: {by: -40, duration: 3.0}
      - move: {by: [1.0, 0, 0], speed: 0.4, phase: forward}
      - yaw: {by: 70, duration: 3.5}
      - hover: 1.0

# atrium: a tall entrance hall with two rows of round pillars, glass display cases between the
# pillars, benches, plants and a reception desk, like the atrium flights of the AR.Drone
# obstacle-avoidance evaluation ("flies closely along the pillars and display cases", "flies
# towards a corner"). 24 x 16 x 7 m with a gallery ledge at 3.5 m.
# Dim light = evening: the skylights dark, a few wall lamps and the lit display cases.
# World: x east, y north, z up, metres. Format: config/scenes/README.md.
name: atrium
description: tall hall with pillars, display cases, benches and a reception desk
default_flight: pillars-pass

materials:
  marble-floor: {texture: marble, albedo: 0.50, contrast: 0.45, tile: 1.6, seed: 201}
  concrete:     {texture: concrete, albedo: 0.55, contrast: 0.40, tile: 2.4, seed: 202, resolution: 1024}
  pillar-stone: {texture: marble, albedo: 0.62, contrast: 0.35, tile: 1.2, seed: 203}
  ceiling:      {texture: ceiling, albedo: 0.75, contrast: 0.30, tile: 2.4, seed: 204}
  skylight:     {texture: tiles, albedo: 0.90, contrast: 0.25, tile: 1.0, seed: 205}
  ledge:        {texture: concrete, albedo: 0.45, contrast: 0.40, tile: 1.5, seed: 206}
  plinth-wood:  {texture: wood, albedo: 0.30, contrast: 0.50, tile: 1.0, seed: 207}
  display-1:    {texture: display, albedo: 0.45, contrast: 1.0, mapping: fit, seed: 211}
  display-2:    {texture: display, albedo: 0.45, contrast: 1.0, mapping: fit, seed: 212}
  display-3:    {texture: display, albedo: 0.45, contrast: 1.0, mapping: fit, seed: 213}
  display-4:    {texture: display, albedo: 0.45, contrast: 1.0, mapping: fit, seed: 214}
  metal:        {texture: metal, albedo: 0.50, contrast: 0.45, tile: 0.5, seed: 221}
  banner-1:     {texture: poster, albedo: 0.60, contrast: 1.0, mapping: fit, seed: 231}
  banner-2:     {texture: poster, albedo: 0.65, contrast: 1.0, mapping: fit, seed: 232}
  banner-3:     {texture: poster, albedo: 0.58, contrast: 1.0, mapping: fit, seed: 233}
  banner-4:     {texture: poster, albedo: 0.62, contrast: 1.0, mapping: fit, seed: 234}
  poster-1:     {texture: poster, albedo: 0.66, contrast: 1.0, mapping: fit, seed: 235}
  poster-2:     {texture: poster, albedo: 0.60, contrast: 1.0, mapping: fit, seed: 236}
  poster-3:     {texture: poster, albedo: 0.70, contrast: 1.0, mapping: fit, seed: 237}
  bench-wood:   {texture: wood, albedo: 0.38, contrast: 0.5, tile: 1.0, seed: 241}
  pot:          {texture: concrete, albedo: 0.30, contrast: 0.5, tile: 0.6, seed: 242, resolution: 256}
  leaves:       {texture: fabric, albedo: 0.12, contrast: 0.9, tile: 0.2, seed: 243, resolution: 256}
  desk-front:   {texture: wood, albedo: 0.28, contrast: 0.55, tile: 1.2, seed: 244}
  desk-top:     {texture: marble, albedo: 0.70, contrast: 0.3, tile: 1.0, seed: 245}
  door-glass:   {texture: display, albedo: 0.35, contrast: 1.0, mapping: fit, seed: 246}
  sculpture:    {texture: metal, albedo: 0.40, contrast: 0.6, tile: 0.4, seed: 247}
  lamp-glass:   {texture: plain, albedo: 0.90, contrast: 0.05, tile: 0.3, seed: 248, resolution: 64}

room:
  min: [0, 0, 0]
  max: [24, 16, 7]
  wall_thickness: 0.3
  floor: marble-floor
  ceiling: ceiling
  walls: concrete

templates:
  pillar:
    type: pillar
    parts:
      - cylinder: {base: [0, 0, 0], radius: 0.35, height: 7.0, sides: 32}
        material: pillar-stone
      - cylinder: {base: [0, 0, 0], radius: 0.42, height: 0.15, sides: 32}
        material: ledge
  # A display case: wooden plinth and a glass cabinet with exhibits, 1.2 x 0.6 m.
  display-case:
    type: display-case
    parts:
      - box: {centre: [0, 0, 0.45], size: [1.2, 0.6, 0.9]}
        material: plinth-wood
      - box: {centre: [0, 0, 1.25], size: [1.2, 0.6, 0.7]}
        material: metal
        faces: {+y: display-1, -y: display-2, +x: display-3, -x: display-4}
      - box: {centre: [0, 0, 1.615], size: [1.24, 0.64, 0.03]}
        material: metal
  bench:
    type: bench
    parts:
      - box: {centre: [0, 0, 0.44], size: [1.8, 0.45, 0.06]}
        material: bench-wood
      - box: {centre: [-0.8, 0, 0.205], size: [0.06, 0.4, 0.41]}
        material: metal
      - box: {centre: [0.8, 0, 0.205], size: [0.06, 0.4, 0.41]}
        material: metal
  plant:
    type: plant
    parts:
      - cylinder: {base: [0, 0, 0], radius: 0.3, height: 0.6, sides: 20}
        material: pot
      - cylinder: {base: [0, 0, 0.6], radius: 0.45, height: 1.1, sides: 14}
        material: leaves

objects:
  # Pillars: two rows of five.
  - {name: pillar-south, template: pillar, position: [4, 5, 0], repeat: {count: 5, step: [4, 0, 0]}}
  - {name: pillar-north, template: pillar, position: [4, 11, 0], repeat: {count: 5, step: [4, 0, 0]}}
  # Display cases between the pillars of the south row, and two more in the middle.
  - {name: case-south, template: display-case, position: [6, 5, 0], repeat: {count: 4, step: [4, 0, 0]}}
  - {name: case-middle-1, template: display-case, position: [9.0, 8.0, 0], yaw: 90}
  - {name: case-middle-2, template: display-case, position: [15.0, 8.0, 0], yaw: 90}
  - {name: bench-north, template: bench, position: [6, 12.6, 0], repeat: {count: 3, step: [5, 0, 0]}}
  - {name: bench-middle, template: bench, position: [12.0, 8.0, 0], yaw: 90}
  - {name: plant-1, template: plant, position: [1.2, 1.2, 0]}
  - {name: plant-2, template: plant, position: [1.2, 14.8, 0]}
  - {name: plant-3, template: plant, position: [22.8, 1.2, 0]}
  - name: reception
    type: desk
    parts:
      - box: {centre: [21.8, 8.0, 0.55], size: [0.8, 3.2, 1.1]}
        material: desk-front
        faces: {top: desk-top}
      - box: {centre: [22.6, 8.0, 0.75], size: [0.6, 3.0, 0.04]}
        material: desk-top
  - name: sculpture
    type: sculpture
    parts:
      - box: {centre: [12.0, 3.0, 0.3], size: [1.0, 1.0, 0.6]}
        material: ledge
      - cylinder: {base: [12.0, 3.0, 0.6], radius: 0.25, height: 1.2, sides: 20}
        material: sculpture
      - box: {centre: [12.0, 3.0, 2.0], size: [0.6, 0.15, 0.6], yaw: 30}
        material: sculpture
  # Gallery ledge all round at 3.5 m, banners above it, posters and doors below.
  - name: gallery
    type: ledge
    parts:
      - box: {min: [0, 0, 3.4], max: [24, 0.5, 3.7]}
        material: ledge
      - box: {min: [0, 15.5, 3.4], max: [24, 16, 3.7]}
        material: ledge
      - box: {min: [0, 0.5, 3.4], max: [0.5, 15.5, 3.7]}
        material: ledge
      - box: {min: [23.5, 0.5, 3.4], max: [24, 15.5, 3.7]}
        material: ledge
  - name: banners
    type: banner
    obstacle: false
    parts:
      - box: {centre: [6, 0.02, 5.2], size: [2.0, 0.04, 2.6]}
        material: banner-1
      - box: {centre: [14, 0.02, 5.2], size: [2.0, 0.04, 2.6]}
        material: banner-2
      - box: {centre: [10, 15.98, 5.2], size: [2.0, 0.04, 2.6]}
        material: banner-3
      - box: {centre: [23.98, 8, 5.2], size: [0.04, 2.6, 2.6]}
        material: banner-4
  - name: posters
    type: poster
    parts:
      - box: {centre: [23.99, 14.9, 1.5], size: [0.02, 0.9, 1.3]}
        material: poster-1
      - box: {centre: [22.9, 15.99, 1.45], size: [1.3, 0.02, 0.9]}
        material: poster-2
      - box: {centre: [23.99, 13.2, 1.7], size: [0.02, 0.6, 0.8]}
        material: poster-3
      - box: {centre: [21.4, 15.99, 1.7], size: [0.6, 0.02, 0.8]}
        material: poster-3
      - box: {centre: [9.0, 0.01, 1.6], size: [0.9, 0.02, 1.3]}
        material: poster-1
  - name: corner-fittings
    type: fittings
    parts:
      - cylinder: {base: [23.9, 15.9, 0], radius: 0.06, height: 7.0, sides: 10}
        material: metal
      - box: {centre: [23.85, 14.1, 0.6], size: [0.3, 0.5, 0.8]}
        material: metal
        faces: {-x: door-glass}
      - box: {centre: [23.2, 15.9, 2.3], size: [0.8, 0.2, 0.3]}
        material: metal
        faces: {-y: poster-2}
  - name: entrance
    type: door
    parts:
      - box: {centre: [0.02, 8.0, 1.3], size: [0.04, 3.0, 2.6]}
        material: metal
        faces: {+x: door-glass}
  - name: wall-lamps
    type: lamp
    obstacle: false
    parts:
      - {box: {centre: [0.05, 4.0, 2.6], size: [0.1, 0.3, 0.3]}, material: lamp-glass}
      - {box: {centre: [0.05, 12.0, 2.6], size: [0.1, 0.3, 0.3]}, material: lamp-glass}
      - {box: {centre: [23.95, 4.0, 2.6], size: [0.1, 0.3, 0.3]}, material: lamp-glass}
      - {box: {centre: [23.95, 12.0, 2.6], size: [0.1, 0.3, 0.3]}, material: lamp-glass}
  - name: skylights
    type: lamp
    obstacle: false
    parts:
      - {box: {centre: [6, 8, 6.99], size: [3.0, 6.0, 0.02]}, material: skylight}
      - {box: {centre: [12, 8, 6.99], size: [3.0, 6.0, 0.02]}, material: skylight}
      - {box: {centre: [18, 8, 6.99], size: [3.0, 6.0, 0.02]}, material: skylight}

lighting:
  normal:
    ambient: 0.14
    lamps:
      - {position: [6, 6, 6.8], intensity: 4.0, direction: [0, 0, -1], exponent: 1, radius: 1.0}
      - {position: [6, 10, 6.8], intensity: 4.0, direction: [0, 0, -1], exponent: 1, radius: 1.0}
      - {position: [12, 6, 6.8], intensity: 4.0, direction: [0, 0, -1], exponent: 1, radius: 1.0}
      - {position: [12, 10, 6.8], intensity: 4.0, direction: [0, 0, -1], exponent: 1, radius: 1.0}
      - {position: [18, 6, 6.8], intensity: 4.0, direction: [0, 0, -1], exponent: 1, radius: 1.0}
      - {position: [18, 10, 6.8], intensity: 4.0, direction: [0, 0, -1], exponent: 1, radius: 1.0}
      - {position: [0.3, 4.0, 2.6], intensity: 0.3}
      - {position: [0.3, 12.0, 2.6], intensity: 0.3}
      - {position: [23.7, 4.0, 2.6], intensity: 0.3}
      - {position: [23.7, 12.0, 2.6], intensity: 0.3}
    emissive: {skylight: 2.5, lamp-glass: 3.0}
  dim:
    ambient: 0.005
    lamps:
      - {position: [0.3, 4.0, 2.6], intensity: 0.08}
      - {position: [0.3, 12.0, 2.6], intensity: 0.08}
      - {position: [23.7, 4.0, 2.6], intensity: 0.08}
      - {position: [23.7, 12.0, 2.6], intensity: 0.08}
      - {position: [6, 5, 1.8], intensity: 0.01}
      - {position: [10, 5, 1.8], intensity: 0.01}
      - {position: [14, 5, 1.8], intensity: 0.01}
      - {position: [18, 5, 1.8], intensity: 0.01}
    emissive: {lamp-glass: 1.5, display-1: 0.06, display-2: 0.06, display-3: 0.06, display-4: 0.06}

flights:
  pillars-pass:
    description: take off in the south aisle and fly east at 0.8 m/s close along the south row of
      pillars and display cases (about 0.45 m from the pillars), then stop and turn
    start: {position: [2.0, 5.8, 0.05], yaw: 0}
    steps:
      - takeoff: {height: 1.3, duration: 2.5}
      - hover: 1.0
      - move: {to: [14.5, 5.8, 1.3], speed: 0.8, accel_time: 1.5, phase: pass}
      - hover: 1.0
      - yaw: {by: 60, duration: 2.5}
      - hover: 1.0
  corner-approach:
    description: take off near the north row and fly towards the north-east corner of the hall,
      stopping 0.45 m from the east wall
    start: {position: [19.0, 11.5, 0.05], yaw: 40}
    steps:
      - takeoff: {height: 1.3, duration: 2.5}
      - hover: 1.0
      - approach: {target: wall-x+, stop_distance: 0.45, speed: 0.7, accel_time: 1.2}
      - hover: 1.5
      - move: {by: [-0.8, 0, 0], speed: 0.4, phase: back-off}
      - yaw: {by: -120, duration: 3.0}
      - hover: 1.0

# A small championship in the paper's wind: four flights, six balloons of four kinds of pilot.
# ballooncomp compete examples/competitions/cup.yaml --out runs/cup
name: Paper Wind Cup
seed: 0
field:
  - {name: Planner, pilot: planner}
  - {name: Hover, pilot: hover}
  - {name: Climber, pilot: climb-then-descend}
  - {name: Random, pilot: random, count: 3}
flights:
  - name: Judge Declared Goal
    scenario: task:jdg
  - name: Pilot Declared Goal
    scenario: task:pdg
  - name: Race to an Area, with a prohibited zone
    scenario: task:rta
    set:
      rules:
        prohibited_zones:
          - {kind: cylinder, center: [0.42, 0.5], radius: 0.03, floor: 0.2, penalty: points, amount: 250}
  - name: Hesitation Waltz, Gordon Bennett, Maximum Distance Time
    scenario: task:sequence

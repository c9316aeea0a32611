<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="ball3"
  instantiationToken="{b3a11c0e-3d2f-4a5b-9c8d-7e6f5a4b3c21}"
  description="A bouncing ball under a ticking clock, FMI 3.0 Model Exchange (a test FMU)"
  generationTool="phri-cosim tests/fmus/c"
  variableNamingConvention="structured">

  <ModelExchange
    modelIdentifier="ball3"
    needsCompletedIntegratorStep="false"
    canGetAndSetFMUState="false"
    canSerializeFMUState="false"/>

  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Bounces"/>
    <Category name="logStatusError" description="Calls that fail"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.01"/>

  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="Time" unit="s"/>
    <Float64 name="h" valueReference="1" causality="output" variability="continuous" initial="exact" start="1"
             unit="m" description="Height of the ball"/>
    <Float64 name="der(h)" valueReference="2" causality="local" variability="continuous" initial="calculated"
             derivative="1" unit="m/s" description="Rate of change of h"/>
    <Float64 name="v" valueReference="3" causality="output" variability="continuous" initial="exact" start="0"
             unit="m/s" description="Velocity of the ball"/>
    <Float64 name="der(v)" valueReference="4" causality="local" variability="continuous" initial="calculated"
             derivative="3" unit="m/s2" description="Rate of change of v"/>
    <Float64 name="g" valueReference="5" causality="parameter" variability="fixed" start="9.81" unit="m/s2"
             description="Gravity"/>
    <Float64 name="e" valueReference="6" causality="parameter" variability="fixed" start="0.7" unit="1" min="0"
             max="1" description="Coefficient of restitution"/>
    <Float64 name="v_min" valueReference="7" causality="parameter" variability="fixed" start="0.1" unit="m/s"
             description="The ball rests after a slower bounce"/>
    <Float64 name="period" valueReference="8" causality="parameter" variability="fixed" start="0.25" unit="s"
             description="Period of the clock's ticks (time events)"/>
    <Float64 name="lift" valueReference="9" causality="input" variability="continuous" start="0" unit="m/s2"
             description="An upward acceleration (a continuous input)"/>
    <Int32 name="level" valueReference="10" causality="input" variability="discrete" start="0"
           description="A discrete input, shown as it is"/>
    <Int32 name="bounces" valueReference="11" causality="output" variability="discrete" initial="calculated"
           description="Bounces so far"/>
    <Boolean name="contact" valueReference="12" causality="output" variability="discrete" initial="calculated"
             description="Whether the ball rests"/>
    <Int32 name="ticks" valueReference="13" causality="output" variability="discrete" initial="calculated"
           description="Ticks of the clock so far"/>
    <Int32 name="shown" valueReference="14" causality="output" variability="discrete" initial="calculated"
           description="The input level, as an output"/>
    <Float64 name="z" valueReference="15" causality="local" variability="continuous" initial="calculated" unit="m"
             description="The event indicator: h, 1 once the ball rests"/>
  </ModelVariables>

  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="12" dependencies=""/>
    <Output valueReference="13" dependencies=""/>
    <Output valueReference="14" dependencies="10"/>
    <ContinuousStateDerivative valueReference="2"/>
    <ContinuousStateDerivative valueReference="4"/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
    <EventIndicator valueReference="15"/>
  </ModelStructure>

</fmiModelDescription>

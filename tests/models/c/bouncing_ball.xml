<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="bouncing_ball"
  guid="{3f4b2a10-8d61-4c2e-9a57-0b0a11ba11e1}"
  description="A ball bouncing on the floor with restitution e; at rest once a bounce is slower than v_min (a test FMU)"
  generationTool="phri-cosim tests/fmus/c"
  variableNamingConvention="structured"
  numberOfEventIndicators="1">

  <ModelExchange
    modelIdentifier="bouncing_ball"
    needsExecutionTool="false"
    completedIntegratorStepNotNeeded="true"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <CoSimulation
    modelIdentifier="bouncing_ball"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="1"/>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Bounces and the ball coming to rest"/>
    <Category name="logStatusError" description="Calls that fail (always logged)"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="h" valueReference="0" description="Height of the ball above the floor"
                    causality="output" variability="continuous" initial="exact">
      <Real start="1" unit="m"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="der(h)" valueReference="1" description="Rate of change of the height"
                    causality="local" variability="continuous" initial="calculated">
      <Real derivative="1" unit="m/s"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="v" valueReference="2" description="Vertical velocity of the ball (up is positive)"
                    causality="output" variability="continuous" initial="exact">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="der(v)" valueReference="3" description="Vertical acceleration of the ball"
                    causality="local" variability="continuous" initial="calculated">
      <Real derivative="3" unit="m/s2"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="g" valueReference="4" description="Gravitational acceleration"
                    causality="parameter" variability="fixed" initial="exact">
      <Real start="9.81" unit="m/s2"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="e" valueReference="5" description="Coefficient of restitution (speed after / before a bounce)"
                    causality="parameter" variability="tunable" initial="exact">
      <Real start="0.7" unit="1" min="0" max="1"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="v_min" valueReference="6" description="Speed after a bounce below which the ball comes to rest"
                    causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1" unit="m/s" min="0"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="bounces" valueReference="7" description="Number of bounces so far"
                    causality="output" variability="discrete" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="contact" valueReference="8" description="True once the ball rests on the floor"
                    causality="output" variability="discrete" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies="1"/>
      <Unknown index="3" dependencies="3"/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="4" dependencies=""/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="4" dependencies="5"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>

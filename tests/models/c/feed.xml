<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="feed"
  guid="{5e6d7c8b-9a0f-4e1d-8c2b-3a4f5e6d7c80}"
  description="A direct feedthrough z = k*u + c + a*sin(omega*t) beside a first-order lag y = x (a test FMU)"
  generationTool="phri-cosim tests/fmus/c"
  variableNamingConvention="structured">

  <CoSimulation
    modelIdentifier="feed"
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
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="1"/>
  </UnitDefinitions>

  <TypeDefinitions>
    <SimpleType name="Position"><Real quantity="Length" unit="m"/></SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Events (the model has none)"/>
    <Category name="logStatusError" description="Calls that fail (always logged)"/>
    <Category name="logStatusDiscard" description="Steps the model cannot take"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="k" valueReference="0" description="Gain of z"
                    causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5" unit="1"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="t_discard" valueReference="1" description="A step that would end later is discarded"
                    causality="parameter" variability="fixed" initial="exact">
      <Real start="1e300" unit="s"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="T" valueReference="2" description="Time constant of the lag"
                    causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1" unit="s" min="0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="u" valueReference="3" description="Input of z and of the lag"
                    causality="input" variability="continuous">
      <Real declaredType="Position" start="0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="v" valueReference="4" description="Input of w"
                    causality="input" variability="continuous">
      <Real declaredType="Position" start="0"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="z" valueReference="5" description="k*u + c + a*sin(omega*t): direct feedthrough from u"
                    causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Position"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="w" valueReference="6" description="v (its dependencies not declared: all inputs)"
                    causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Position"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="y" valueReference="7" description="The lag's state: no feedthrough"
                    causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Position"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="x" valueReference="8" description="State of the lag, der(x) = (u - x)/T"
                    causality="local" variability="continuous" initial="exact">
      <Real declaredType="Position" start="0" displayUnit="mm"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="position" valueReference="8" description="The state x by another name (an alias)"
                    causality="local" variability="continuous" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="rate" valueReference="9" description="1/T"
                    causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="1/s"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="c" valueReference="10" description="Offset of z"
                    causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Position" start="0"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="a" valueReference="11" description="Amplitude of z's sine"
                    causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Position" start="0"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="omega" valueReference="12" description="Angular frequency of z's sine"
                    causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="steps" valueReference="13" description="Steps taken"
                    causality="local" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="anonymous_log" valueReference="14"
                    description="Log the discarded step's message with a NULL componentEnvironment"
                    causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="6" dependencies="4" dependenciesKind="dependent"/>
      <Unknown index="7"/>
      <Unknown index="8" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="11"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
